# Overrides for driving an arm (docs/hardware.md): pass this file after the scenario's,
#   ros2 run robotctl_ros <law> --ros-args --params-file config/<scenario>.yaml \
#       --params-file config/hardware/bringup.yaml
# The node-specific entries win over the scenario's `/**` ones.
controller:
  ros__parameters:
    use_sim_time: false      # wall-clock stamps from the driver; no /clock
    autostart: false         # step through configure / activate yourself
observer:
  ros__parameters:
    use_sim_time: false
    autostart: false
recorder:
  ros__parameters:
    use_sim_time: false
