# An OctoMap octree as a message: the upstream octomap_msgs/Octomap definition (its MD5 sum,
# 9a45536b45c5e409cd49f04bb2d9999f, is checked by dsp's tests).
Header header

# true: a binary tree (free/occupied bits, as in a .bt file); false: a full tree (.ot payloads)
bool binary

# the octree class, e.g. OcTree or ColorOcTree
string id

# edge of the smallest voxel, metres
float64 resolution

# the tree's node stream (what liboctomap's writeBinaryData / writeData write, no file header)
int8[] data
