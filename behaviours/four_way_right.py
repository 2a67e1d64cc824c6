"""Four-way crossing: turn right."""

NAME = "four_way_right"
REGION_KINDS = ("four_way",)
INPUTS = ("class_of_view", "class_of_contact", "class_of_turned_angle")  # at sight, with memory
ENTRY = "any"
EXIT = "right"
ENDS = "region_left"
