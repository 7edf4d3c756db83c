<?xml version="1.0" encoding="UTF-8"?>
<!--
  throughput.xml: default.xml tuned for the most experience per second on one machine.

  For: many actors with cheap environments, where the replay service's intake is the limit
  and a few milliseconds of extra latency do not matter. Still lossless (RELIABLE + KEEP_ALL
  with resource limits) and on shared memory plus loopback UDP; what changes is the depth of
  the experience queues (more chunks in flight absorb scheduling hiccups on a busy machine).
  Parameters, requests, replies, status and control are as in default.xml.

  Trade-offs: memory (up to 32 chunks per actor writer, 1,024 in the replay's reader, a
  16 MiB shared-memory segment per process) and freshness: with a rate-limited replay the
  actors may be further ahead of what the learner has seen. Publication stays synchronous:
  on 2 cores the asynchronous sending thread of every writer took CPU from the one reader
  that does the work (4.85 M transitions/s of 16 KB chunks into the reader, 0.49 M into the
  replay's classes, against default.xml's 3.77 M and 1.98 M).
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <!-- Shared memory: segment_size bounds the largest message in flight per participant;
           16 MiB: room for deep experience queues of large chunks. -->
      <transport_descriptor>
        <transport_id>ddsrl_shm</transport_id>
        <type>SHM</type>
        <segment_size>16777216</segment_size>
      </transport_descriptor>
      <!-- UDP on loopback only. maxInitialPeersRange: how many participants per host the
           unicast discovery probes (a fleet is replay + learner + launcher + N actors). -->
      <transport_descriptor>
        <transport_id>ddsrl_udp_loopback</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
        <maxInitialPeersRange>64</maxInitialPeersRange>
        <!-- 4 MiB socket buffers (capped by net.core.[rw]mem_max): see default.xml. -->
        <sendBufferSize>4194304</sendBufferSize>
        <receiveBufferSize>4194304</receiveBufferSize>
      </transport_descriptor>
    </transport_descriptors>

    <participant profile_name="ddsrl.participant">
      <rtps>
        <userTransports>
          <transport_id>ddsrl_shm</transport_id>
          <transport_id>ddsrl_udp_loopback</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <discovery_config>
            <!-- A SIGKILLed process is forgotten after leaseDuration: shorter frees its
                 resources sooner, longer tolerates a stalled process. -->
            <leaseDuration><sec>10</sec></leaseDuration>
            <leaseAnnouncement><sec>2</sec></leaseAnnouncement>
            <initialAnnouncements>
              <count>5</count>
              <period><nanosec>100000000</nanosec></period>
            </initialAnnouncements>
          </discovery_config>
          <initialPeersList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </initialPeersList>
        </builtin>
      </rtps>
    </participant>

    <!-- Experience (actor -> replay): lossless, twice default.xml's chunks in flight per
         writer and a reader with room for 1,024, with default.xml's timing (heartbeats every
         20 ms, acknowledgements and repairs at once). Measured with `ddsrl bench transport`
         (README): the most CartPole DQN chunks into the replay process of the depths tried
         (16, 32, 64 and 256 per writer; 64, 256 and 1,024 in the reader). Deeper writer
         histories let 4 writers on 2 cores run ahead of the one replay and starve it of CPU
         (256 per writer: 2.8 k to 10.9 k chunks/s). -->
    <data_writer profile_name="ddsrl.experience.writer">
      <topic>
        <historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos>
          <max_samples>32</max_samples>
          <max_instances>1</max_instances>
          <max_samples_per_instance>32</max_samples_per_instance>
          <allocated_samples>16</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
          <max_blocking_time><nanosec>100000000</nanosec></max_blocking_time>
        </reliability>
        <durability><kind>VOLATILE</kind></durability>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
      </qos>
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>20000000</nanosec></heartbeatPeriod>
        <nackResponseDelay><sec>0</sec><nanosec>0</nanosec></nackResponseDelay>
      </times>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <!-- The replay's reader: room for 32 writers' histories. -->
    <data_reader profile_name="ddsrl.experience.reader">
      <topic>
        <historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos>
          <max_samples>1024</max_samples>
          <max_instances>1</max_instances>
          <max_samples_per_instance>1024</max_samples_per_instance>
          <allocated_samples>64</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
      <!-- Acknowledge at once (see the writer's timing). -->
      <times><heartbeatResponseDelay><sec>0</sec><nanosec>0</nanosec></heartbeatResponseDelay></times>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- Parameters (learner -> actors, launcher): only the newest matters. TRANSIENT_LOCAL
         with KEEP_LAST 1 hands a late or restarted actor the current policy at once. -->
    <data_writer profile_name="ddsrl.parameters.writer">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
          <max_blocking_time><nanosec>100000000</nanosec></max_blocking_time>
        </reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="ddsrl.parameters.reader">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- Sample requests and priorities (learner -> replay): small and never to be lost. -->
    <data_writer profile_name="ddsrl.request.writer">
      <topic><historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos><max_samples>256</max_samples><max_instances>1</max_instances>
          <max_samples_per_instance>256</max_samples_per_instance></resourceLimitsQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind>
          <max_blocking_time><nanosec>100000000</nanosec></max_blocking_time></reliability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="ddsrl.request.reader">
      <topic><historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos><max_samples>1024</max_samples><max_instances>1</max_instances>
          <max_samples_per_instance>1024</max_samples_per_instance></resourceLimitsQos></topic>
      <qos><reliability><kind>RELIABLE</kind></reliability></qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- Sample replies (replay -> learner): batches the learner asked for; lossless. -->
    <!-- KEEP_LAST, not KEEP_ALL: a SIGKILLed learner's reader stays matched until its lease
         ends (10 s) and never acknowledges, so a KEEP_ALL history fills and every reply to the
         restarted learner waits for that lease. Lossless all the same on this host: the
         replay only answers requests, at most 64 waiting per learner, so a living learner
         never has more than 64 replies unacknowledged, and the oldest of 128 is long
         acknowledged when it goes. (multihost.xml keeps KEEP_ALL: repairs over a lossy link
         can take longer than 128 replies.) -->
    <data_writer profile_name="ddsrl.reply.writer">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>128</depth></historyQos>
        <resourceLimitsQos><max_samples>128</max_samples><max_instances>1</max_instances>
          <max_samples_per_instance>128</max_samples_per_instance></resourceLimitsQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind>
          <max_blocking_time><nanosec>100000000</nanosec></max_blocking_time></reliability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="ddsrl.reply.reader">
      <topic><historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos><max_samples>64</max_samples><max_instances>1</max_instances>
          <max_samples_per_instance>64</max_samples_per_instance></resourceLimitsQos></topic>
      <qos><reliability><kind>RELIABLE</kind></reliability></qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- Learner group (fleet.learners > 1: Gradient, LearnerState, learner -> learners): every
         update's gradients, one combination at a time. RELIABLE, for a lost part stalls the
         round for the peer timeout; KEEP_LAST, not KEEP_ALL, so that a dead peer's reader
         (matched until its lease ends) never blocks the living: a peer is at most one round
         behind, and 32 samples are many rounds and heartbeats. -->
    <data_writer profile_name="ddsrl.group.writer">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>32</depth></historyQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind>
          <max_blocking_time><nanosec>100000000</nanosec></max_blocking_time></reliability>
      </qos>
      <!-- A lost fragment of a gradient (over UDP, a few hundred KB in 64 KB fragments) stalls
           both members until it is repaired: a heartbeat every 5 ms asks for the repair soon. -->
      <times><heartbeatPeriod><sec>0</sec><nanosec>5000000</nanosec></heartbeatPeriod></times>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="ddsrl.group.reader">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>64</depth></historyQos></topic>
      <qos><reliability><kind>RELIABLE</kind></reliability></qos>
      <times><heartbeatResponseDelay><sec>0</sec><nanosec>0</nanosec></heartbeatResponseDelay></times>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- Status heartbeats (every process -> launcher): the newest few are enough.
         TRANSIENT_LOCAL: a launcher whose discovery of a process completes late still gets
         its latest heartbeat (and sees "ready" at once).
         ASYNCHRONOUS (here and on ddsrl.control.writer): a synchronous write sends on the
         caller's thread, and Fast DDS's first send to the shared-memory port of a process that
         died checks that port's health for healthy_check_timeout_ms (1 s) first. The launcher's
         supervisor loop paid that second when an actor was SIGKILLed (its Roster went to the
         dead actor's port) and Ctrl-C waited for it: fleet_evaluation-off-loop took 0.96 s to
         obey in 3 of 35 runs under load, in none of 30 since. The participant's one sending
         thread then waits instead, and a second write to a writer it is stuck on (the Roster
         of the restart, half a second later; the replay's ReplayProgress, which shares this
         profile) still waits for the rest of that second: a mitigation, not a cure. -->
    <data_writer profile_name="ddsrl.status.writer">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>4</depth></historyQos></topic>
      <qos>
        <publishMode><kind>ASYNCHRONOUS</kind></publishMode>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="ddsrl.status.reader">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>64</depth></historyQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- Control (launcher -> all): stop and checkpoint commands; reliable. TRANSIENT_LOCAL:
         a process whose discovery of the launcher completes just after the stop was written
         (one started by hand a moment ago) still gets it while the launcher waits. -->
    <data_writer profile_name="ddsrl.control.writer">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>16</depth></historyQos></topic>
      <qos>
        <publishMode><kind>ASYNCHRONOUS</kind></publishMode>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
    </data_writer>
    <data_reader profile_name="ddsrl.control.reader">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>16</depth></historyQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
    </data_reader>
  </profiles>
</dds>
