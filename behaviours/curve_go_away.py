"""Go away from the wall of a curve the robot has hit."""

NAME = "curve_go_away"
REGION_KINDS = ("curve",)
INPUTS = ("class_of_contact", "class_of_turned_angle")  # "blind"
ENTRY = "any"
EXIT = "away"
ENDS = "contact_released"
