"""Go away from the wall of a three-way crossing the robot has hit."""

NAME = "three_way_go_away"
REGION_KINDS = ("three_way",)
INPUTS = ("class_of_contact", "class_of_turned_angle")  # "blind"
ENTRY = "any"
EXIT = "away"
ENDS = "contact_released"
