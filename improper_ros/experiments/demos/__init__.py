"""ROS process orchestration: the queue and cartpole demos and the latency bench start real nodes
as processes that talk over DDS, each graph on its own ROS_DOMAIN_ID."""
