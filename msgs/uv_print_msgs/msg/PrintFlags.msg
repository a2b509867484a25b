# What nav_msgs/Path cannot carry about a reference path: per pose, whether the move
# arriving there prints (feed) or is a link (rapid) move, and where it came from.
# Published next to /reference_path; header.stamp equals that path's stamp, and the arrays
# have one entry per pose of that path.

std_msgs/Header header
string source_file
bool[] print
uint32[] source_line
