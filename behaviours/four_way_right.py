"""Four-way crossing: turn right."""

NAME = "four_way_right"
REGION_KINDS = ("four_way",)
INPUTS = ("class_of_contact", "class_of_turned_angle")  # "blind"
ENTRY = "any"
EXIT = "right"
ENDS = "region_left"
