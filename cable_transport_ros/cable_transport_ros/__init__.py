"""rclpy helpers shared by the cable_transport node packages (no core code here)."""
