"""Four-way crossing: go straight across."""

NAME = "four_way_straight"
REGION_KINDS = ("four_way",)
INPUTS = ("class_of_view", "class_of_contact")        # "at sight"
ENTRY = "any"
EXIT = "straight"
ENDS = "region_left"
