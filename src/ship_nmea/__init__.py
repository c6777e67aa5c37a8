"""ship_nmea: NMEA 0183 (IEC 61162-1) sentences in and out, GPX routes; ROS-free.

:mod:`ship_nmea.sentence` frames sentences (checksum, line ends, length), :mod:`ship_nmea.encode`
turns SI values into the bridge's output sentences, :mod:`ship_nmea.parse` validates what a chart
plotter sends (HTC, APB, RMB, XTE) into typed values or a counted rejection (:mod:`ship_nmea.received`), and
:mod:`ship_nmea.gpx` reads a GPX route into NED waypoints. Layer 1: imports ``ship_base`` only
(``tests/test_layers.py``). The sentences, fields and resolutions: ``docs/nmea.md``.
"""
