"""The ``robosubtask`` command line: the only layer that joins the simulator and the segmenter."""
