"""Retargeting a user's humanoid BVH onto the dataset's skeleton and back (issue 13):
names.py maps joints, source.py reads units and the up axis, transfer.py moves rotations
through world space, contacts.py keeps the feet planted, fixtures.py writes the project's
own source skeletons. web/src/retarget/ is the same in TypeScript."""
