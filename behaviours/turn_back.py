"""Turn back in a dead end: face about and leave by the side it came in by, feeling the walls and counting the turn.

This sixteenth behaviour goes beyond the paper: its maze has no dead ends, so its fifteen
behaviours never leave a region by the side they entered it by. A bigger maze with dead ends
(the bundled map maze) needs one, and it shows the plugin kit at work: a module of constants
that the coordinator discovers, checks with navmem.check_behaviour and learns by Q-learning
like the others. It is blind, like the curves': the wall ahead is all there is to see, and
the turned angle tells when the robot faces the way out (half a turn).
"""

NAME = "turn_back"
REGION_KINDS = ("dead_end",)
INPUTS = ("class_of_contact", "class_of_turned_angle")  # "blind", with memory
ENTRY = "any"
EXIT = "back"
ENDS = "region_left"
# No reversing: backing out would leave the robot in the next region facing the dead end, the way it
# came (the ping-pong of a go-away that backs across a border); it must face about and drive out.
ACTIONS = ("forward", "curve_left", "curve_right", "spin_left", "spin_right")
