"""ship_base: the bottom layer, no ROS: validated YAML configuration, units and angles, alarms, figure helpers.

Every other package may import it; it imports none of them (``tests/test_layers.py``).
"""
