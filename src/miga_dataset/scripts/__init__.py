"""Console scripts of the MiGA dataset tools (draccus flags, LeRobot style)."""
