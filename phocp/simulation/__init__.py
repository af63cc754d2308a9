"""The simulation layer: a system integrated by CVODES or IDAS from a consistent start
(:mod:`.simulate`)."""
