"""The tuning core, ROS-free: what determines a run (``settings``), the generation loop with its
checkpoint and replay (``tuning``), campaigns of seeds evaluated together (``campaign``) and a run
directory's files (``files``)."""
