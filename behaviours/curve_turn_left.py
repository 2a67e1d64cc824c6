"""Turn to the left through a simple curve, feeling the walls and counting the turned angle."""

NAME = "curve_turn_left"
REGION_KINDS = ("curve",)
INPUTS = ("class_of_contact", "class_of_turned_angle")  # "blind"
ENTRY = "any"
EXIT = "left"
ENDS = "region_left"
