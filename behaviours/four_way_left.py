"""Four-way crossing: turn left."""

NAME = "four_way_left"
REGION_KINDS = ("four_way",)
INPUTS = ("class_of_view", "class_of_contact", "class_of_turned_angle")  # at sight, with memory
ENTRY = "any"
EXIT = "left"
ENDS = "region_left"
