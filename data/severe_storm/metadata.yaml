rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data: null
  duration:
    nanoseconds: 10799500000000
  files:
  - duration:
      nanoseconds: 10799500000000
    message_count: 43200
    path: severe_storm.mcap
    starting_time:
      nanoseconds_since_epoch: 1766000000000000000
  message_count: 43200
  relative_file_paths:
  - severe_storm.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 1766000000000000000
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 21600
    topic_metadata:
      name: /demo_viaduct/wind/pier4_mast
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 854775807
          sec: 9223372036
        depth: 100
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 854775807
          sec: 9223372036
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 854775807
          sec: 9223372036
        reliability: reliable
      serialization_format: cdr
      type: cw_msgs/msg/WindSample
      type_description_hash: 
        RIHS01_585d086358b9731fbdd4018f77d6b7fd3dd2b72b707c3f0ea6d7a5f7177915e9
  - message_count: 21600
    topic_metadata:
      name: /demo_viaduct/wind/abutment_west
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 854775807
          sec: 9223372036
        depth: 100
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 854775807
          sec: 9223372036
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 854775807
          sec: 9223372036
        reliability: reliable
      serialization_format: cdr
      type: cw_msgs/msg/WindSample
      type_description_hash: 
        RIHS01_585d086358b9731fbdd4018f77d6b7fd3dd2b72b707c3f0ea6d7a5f7177915e9
  version: 9
