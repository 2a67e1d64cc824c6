"""Three-way crossing entered from its stem (the wall ahead): turn right."""

NAME = "three_way_stem_right"
REGION_KINDS = ("three_way",)
INPUTS = ("class_of_view", "class_of_contact", "class_of_turned_angle")  # at sight, with memory
ENTRY = "wall_ahead"
EXIT = "right"
ENDS = "region_left"
