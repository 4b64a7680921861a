"""Every file format the project reads or writes (``docs/io.md``).

Domain packages (acoustics, data, whales, planning, sim, plots) never import
this package; the CLI, the console and the ROS nodes combine its readers and
writers with them.
"""
