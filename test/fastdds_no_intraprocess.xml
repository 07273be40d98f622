<?xml version="1.0" encoding="UTF-8"?>
<!-- The tests' Fast DDS profile (conftest.py): intraprocess delivery off. Fast DDS 2.14 can
     deadlock when participants of one process (a test's several rclpy contexts) discover each
     other while one is being destroyed: the discovery listener holding its lock waits for a
     reader's, an intraprocess heartbeat holds that one, and rcl_node_fini waits for the
     listener with the GIL held (so no pytest timeout can fire). docs/testing.md. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <library_settings>
    <intraprocess_delivery>OFF</intraprocess_delivery>
  </library_settings>
</dds>
