"""Hardware drivers for the TurtleBot 2: they know nothing of VGPN (bytes in, typed records out)."""
