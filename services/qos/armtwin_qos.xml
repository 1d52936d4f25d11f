<?xml version="1.0" encoding="UTF-8"?>
<!--
  armtwin's DDS QoS (Fast DDS 2.9 XML profiles). The services load this file
  unless FASTRTPS_DEFAULT_PROFILES_FILE names another; a file of your own
  should define the same profile names (a missing one falls back to Fast
  DDS's defaults, with a warning in the log).

  command / state / reset: keep-last, volatile (a sample from before a
    process started means nothing to it). Their writers are reliable, their
    readers best effort: lockstep is made reliable by the client, which
    repeats an unanswered reset or command, and the twin, which answers a
    repeat with its state (docs/protocol.md, "Repeats"). A reliable reader
    would deliver a repeat only after the sample lost before it, which DDS
    repairs at the writer's next periodic heartbeat, seconds later; a best
    effort one delivers it at once. A reliable reader of another client
    still matches these writers.
  disturbance: reliable and transient-local, one sample per instance (twin id,
    disturbance id), so a twin that starts later still receives it.
  status: reliable, transient-local, the last one per (twin, service): a
    client that starts late sees every twin's latest health at once.
  metrics: reliable, transient-local, the last 1000 episodes, for a
    dashboard that joins in the middle of a training.

  Resource limits: a domain holds up to 256 twins and 4096 live
  disturbances. Every topic is keyed by the twin id (the disturbance topic
  by (twin, disturbance id), the status topic by (twin, service)) and a
  reader keeps every instance it hears of, its own twin's or not, so each
  reader and writer may hold 256 instances (1024 for statuses, 4096 for
  disturbances; Fast DDS's default is 10), each as deep as its history.
  Past a limit a write fails with a message naming it, and a twin whose
  reader rejects a sample says so in its status.

  Filtering (docs/protocol.md, "Filtering"): a twin reads command, reset
  and disturbance, and armtwin's lockstep client reads state and status,
  through a content filter on the twin id, which armtwin's writers evaluate
  on their side: a twin is not sent other twins' samples. Two settings go
  with it:
  - command, reset and state writers send no heartbeat piggybacked on their
    data (disable_heartbeat_piggyback). A writer that keeps the last N
    samples and whose filtered readers never see one (and so never
    acknowledge) would otherwise add a heartbeat for every reader to each
    sample once N were written, and every twin of the domain would wake,
    answer it and be sent a GAP, for each sample of another twin. Their
    periodic heartbeat (Fast DDS's default, every 3 s) stays: in lockstep,
    where no later sample can reveal a lost one, it was and is what has a
    lost command or state sent again. A shorter one would cost every
    filtered twin a wake-up per period for each such writer that has
    written, for as long as the writer lives: in armtwin's measurements the
    writer kept sending it to readers that filter everything out.
  - every writer filters for up to 256 readers on its side (Fast DDS's
    default is 32). Fast DDS 2.9 has no XML form of it
    (writer_resource_limits.reader_filters_allocation); services/dds/dds.cc
    sets it on every writer it creates.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <!-- Discovery announces itself often at start (20 times, 100 ms apart)
         and every second after, so a service started late, or a burst of
         lost announcements on a loaded host, costs a second, not Fast DDS's
         default three; a peer is given up after 10 s of silence. -->
    <participant profile_name="armtwin_participant">
      <rtps>
        <name>armtwin</name>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>10</sec></leaseDuration>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
            <initialAnnouncements>
              <count>20</count>
              <period><nanosec>100000000</nanosec></period>
            </initialAnnouncements>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>

    <data_writer profile_name="command_writer">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <disable_heartbeat_piggyback>true</disable_heartbeat_piggyback>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>16</depth></historyQos>
        <resourceLimitsQos><max_samples>4096</max_samples><max_instances>256</max_instances><max_samples_per_instance>16</max_samples_per_instance></resourceLimitsQos>
      </topic>
    </data_writer>
    <data_reader profile_name="command_reader">
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>16</depth></historyQos>
        <resourceLimitsQos><max_samples>4096</max_samples><max_instances>256</max_instances><max_samples_per_instance>16</max_samples_per_instance></resourceLimitsQos>
      </topic>
    </data_reader>

    <data_writer profile_name="state_writer">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <disable_heartbeat_piggyback>true</disable_heartbeat_piggyback>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>16</depth></historyQos>
        <resourceLimitsQos><max_samples>4096</max_samples><max_instances>256</max_instances><max_samples_per_instance>16</max_samples_per_instance></resourceLimitsQos>
      </topic>
    </data_writer>
    <data_reader profile_name="state_reader">
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>64</depth></historyQos>
        <resourceLimitsQos><max_samples>16384</max_samples><max_instances>256</max_instances><max_samples_per_instance>64</max_samples_per_instance></resourceLimitsQos>
      </topic>
    </data_reader>

    <data_writer profile_name="reset_writer">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <disable_heartbeat_piggyback>true</disable_heartbeat_piggyback>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>4</depth></historyQos>
        <resourceLimitsQos><max_samples>1024</max_samples><max_instances>256</max_instances><max_samples_per_instance>4</max_samples_per_instance></resourceLimitsQos>
      </topic>
    </data_writer>
    <data_reader profile_name="reset_reader">
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>4</depth></historyQos>
        <resourceLimitsQos><max_samples>1024</max_samples><max_instances>256</max_instances><max_samples_per_instance>4</max_samples_per_instance></resourceLimitsQos>
      </topic>
    </data_reader>

    <data_writer profile_name="disturbance_writer">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos><max_samples>4096</max_samples><max_instances>4096</max_instances><max_samples_per_instance>1</max_samples_per_instance></resourceLimitsQos>
      </topic>
    </data_writer>
    <data_reader profile_name="disturbance_reader">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos><max_samples>4096</max_samples><max_instances>4096</max_instances><max_samples_per_instance>1</max_samples_per_instance></resourceLimitsQos>
      </topic>
    </data_reader>

    <data_writer profile_name="status_writer">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos><max_samples>1024</max_samples><max_instances>1024</max_instances><max_samples_per_instance>1</max_samples_per_instance></resourceLimitsQos>
      </topic>
    </data_writer>
    <data_reader profile_name="status_reader">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>16</depth></historyQos>
        <resourceLimitsQos><max_samples>16384</max_samples><max_instances>1024</max_instances><max_samples_per_instance>16</max_samples_per_instance></resourceLimitsQos>
      </topic>
    </data_reader>

    <data_writer profile_name="metrics_writer">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1000</depth></historyQos>
        <resourceLimitsQos><max_samples>256000</max_samples><max_instances>256</max_instances><max_samples_per_instance>1000</max_samples_per_instance></resourceLimitsQos>
      </topic>
    </data_writer>
    <data_reader profile_name="metrics_reader">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1000</depth></historyQos>
        <resourceLimitsQos><max_samples>256000</max_samples><max_instances>256</max_instances><max_samples_per_instance>1000</max_samples_per_instance></resourceLimitsQos>
      </topic>
    </data_reader>

    <!-- armtwin/reference: one desired path an episode, kept for viewers that
         join late (the current episode's only). -->
    <data_writer profile_name="reference_writer">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos><max_samples>256</max_samples><max_instances>256</max_instances><max_samples_per_instance>1</max_samples_per_instance></resourceLimitsQos>
      </topic>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="reference_reader">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos><max_samples>256</max_samples><max_instances>256</max_instances><max_samples_per_instance>1</max_samples_per_instance></resourceLimitsQos>
      </topic>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>
  </profiles>
</dds>
