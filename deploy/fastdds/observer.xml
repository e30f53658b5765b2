<?xml version="1.0" encoding="UTF-8" ?>
<!-- A passive observer of a railsan run on this host (docs/dds.md, "Writing a client"): shared memory as
     railsan's shm.xml (a participant on Fast DDS's built-in default does not see a shm-only one), and
     a reader profile, railsan_observer_reader (RELIABLE, TRANSIENT_LOCAL, 64 samples per instance):
     an observer within 64 samples of the run gets every one. Where samples must be repaired (a lossy
     network), start the server with keep-samples 64 too, so that it can resend as many. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>railsan_observer_shm</transport_id>
        <type>SHM</type>
        <segment_size>8388608</segment_size>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="railsan_observer" is_default_profile="true">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>railsan_observer_shm</transport_id>
        </userTransports>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>1</sec><nanosec>500000000</nanosec></leaseDuration>
            <leaseAnnouncement><nanosec>100000000</nanosec></leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>
    <data_reader profile_name="railsan_observer_reader" is_default_profile="true">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>64</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>32768</max_samples>
          <max_instances>512</max_instances>
          <max_samples_per_instance>64</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
    </data_reader>
  </profiles>
</dds>
