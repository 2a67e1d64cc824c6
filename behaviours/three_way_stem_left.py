"""Three-way crossing entered from its stem (the wall ahead): turn left."""

NAME = "three_way_stem_left"
REGION_KINDS = ("three_way",)
INPUTS = ("class_of_view", "class_of_contact", "class_of_turned_angle")  # at sight, with memory
ENTRY = "wall_ahead"
EXIT = "left"
ENDS = "region_left"
