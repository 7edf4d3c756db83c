<?xml version="1.0" encoding="UTF-8"?>
<!--
  best_effort.xml: experience may be lost; actors never wait for the replay.

  For: off-policy runs (DQN) where fresh data beats complete data, and for measuring how much
  the replay keeps up with. Experience goes BEST_EFFORT with KEEP_LAST queues: no
  acknowledgements, no retransmissions, no back-pressure. Everything that must arrive stays
  reliable: parameters (transient-local, so late actors get the newest), sample requests,
  replies and priorities (a lost request would starve the learner), status and control.

  Do not use it for on-policy runs (PPO, A2C, TRPO): a lost rollout chunk stalls the learner
  until the actor's next one, and the replay's rate limiter cannot hold actors back.
  Trade-offs: throughput for completeness; `ddsrl bench transport` reports the loss.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <!-- Shared memory: segment_size bounds the largest message in flight per participant;
           4 MiB holds a 256x256 policy (about 300 KB) many times over. -->
      <transport_descriptor>
        <transport_id>ddsrl_shm</transport_id>
        <type>SHM</type>
        <segment_size>4194304</segment_size>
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

    <!-- Experience (actor -> replay): BEST_EFFORT, KEEP_LAST. A write never blocks: when the
         replay falls behind, the oldest chunks in its queue are overwritten and lost. The
         replay notices the gap in chunk numbers and restarts that actor's n-step streams
         (its `stream_breaks` counter), so no return spans missing steps. -->
    <data_writer profile_name="ddsrl.experience.writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>16</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
        <data_reader profile_name="ddsrl.experience.reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>64</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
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
