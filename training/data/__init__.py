"""Data: BVH I/O, quaternions, the skeleton check, pose vectors and forward kinematics
(bvh, quat, skeleton, pose), the prepared cache with its clip-level split (dataset) and
training windows cut from it (windows)."""
