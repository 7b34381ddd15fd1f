# One reading with the time and frame of the model state it belongs to (crimp_twin publishes
# its motor current and energy as these, beside the headerless std_msgs/Float64 topics).
std_msgs/Header header
float64 data
