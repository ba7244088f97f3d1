"""execplain on ROS 2: the ``execplain_interfaces`` package (``interfaces/``), its build against
the ROS 2 wheels (:mod:`execplain.service.ros.build`, ``execplain ros setup``) and the node
(:mod:`execplain.service.ros.node`, ``execplain ros node``), a client of the REST service. rclpy is
imported only by the node."""
