"""multigait message layer: robot constants, gait table, labelled-array codecs, topics, QoS."""
