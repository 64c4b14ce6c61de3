# Only position is available, orientation is empty.
uint8 UNAVAILABLE=0
# The orientation can be determined along the x-axis, but not its sign.
uint8 SIGN_UNKNOWN=1
# The full orientation is available.
uint8 AVAILABLE=2

geometry_msgs/PoseWithCovariance pose_with_covariance
# Twist is expressed in the object frame (pose orientation), as in Autoware.
geometry_msgs/TwistWithCovariance twist_with_covariance
geometry_msgs/AccelWithCovariance acceleration_with_covariance
uint8 orientation_availability
bool is_stationary
