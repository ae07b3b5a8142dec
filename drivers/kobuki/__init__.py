"""Direct serial driver for the Kobuki base (TurtleBot 2), and its hardware-free twin.

Modules, kept apart like kobuki_core's codec, packet finder and modules:

* ``protocol`` -- framing and checksum; ``feedback`` / ``commands`` -- the typed sub-payloads;
* ``packet_finder`` -- bytes in, checked frames out (resynchronises, never raises);
* ``kinematics``, ``odometry``, ``battery``, ``events`` -- what the driver computes from frames;
* ``connection`` -- the connection lifecycle machine; ``errors`` -- the exceptions;
* ``driver`` -- :class:`~drivers.kobuki.driver.KobukiDriver`, pyserial and a reader thread;
* ``fake_firmware`` -- :class:`~drivers.kobuki.fake_firmware.FakeKobuki` on a pseudo-terminal;
* ``square`` -- a closed-loop square on odometry (the demo).

Nothing here imports ``vgpn_bt``.
"""
