description: >-
  ROS 1 bridge. Publishes the graph's drive commands to the car's ROS stack as
  ackermann_msgs/AckermannDriveStamped over TCPROS (registered with the ROS master, so the
  F1TENTH Ackermann mux or any rospy/roscpp node subscribes as to any ROS node): steering in rad,
  speed in m/s, header stamp = the capture time of the frame the command was made from. At most
  max_rate_hz messages a second (the newest command wins); one zero-speed message when the input
  goes stale or closes. A master that is down or restarts is retried; the graph never waits.
  Build with GAZEFLOW_FEATURES=ros1-bridge/ros.
inputs:
  command: {type: drive_command, doc: "steering (rad, positive left) and speed (m/s), e.g. the policy's"}
outputs: {}
params:
  master_uri: {type: string, default: "", doc: "the ROS master, http://HOST:PORT; empty = ROS_MASTER_URI, then http://localhost:11311"}
  topic: {type: string, default: /nav, doc: "the topic to publish on: /nav on the paper's car (into the Ackermann mux); the stock F1TENTH mux input is /vesc/high_level/ackermann_cmd_mux/input/nav_0"}
  ros_node_name: {type: string, default: "", doc: "the ROS node name; empty = gazeflow_ plus this node's id"}
  frame_id: {type: string, default: base_link, doc: "header.frame_id of the messages"}
  max_rate_hz: {type: float, default: 50.0, doc: "at most this many messages a second; commands arriving faster are replaced by the newest"}
  stale_ms: {type: float, default: 250.0, doc: "with no command for this long, one zero-speed message (steering kept) is sent, and again when the input closes"}
