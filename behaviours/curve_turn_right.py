"""Turn to the right through a simple curve, feeling the walls and counting the turned angle."""

NAME = "curve_turn_right"
REGION_KINDS = ("curve",)
INPUTS = ("class_of_contact", "class_of_turned_angle")  # "blind"
ENTRY = "any"
EXIT = "right"
ENDS = "region_left"
