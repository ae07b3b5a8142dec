"""vgpn-bt: voice-guided pointing robot navigation for a TurtleBot 2, without ROS."""
