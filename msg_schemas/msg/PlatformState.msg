# State of the moving platform P of a parallel kinematic machine.
# All quantities are in the frame header.frame_id (the robot base frame, frame 0), SI units.
# pose:  position of the origin of P and orientation of P (unit quaternion x, y, z, w).
# twist: linear velocity of the origin of P and angular velocity of P (not Euler-angle rates).
# accel: second time derivative of the position of the origin of P and angular acceleration.
std_msgs/Header header
geometry_msgs/Pose pose
geometry_msgs/Twist twist
geometry_msgs/Accel accel
