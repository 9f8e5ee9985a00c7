"""rosbag2 reading and writing (MCAP and sqlite3) through the rosbags library."""
