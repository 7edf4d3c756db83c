<?xml version="1.0" encoding="UTF-8"?>
<!--
  default.xml: the profile every ddsrl command uses unless given another with (its qos option).

  For: a fleet on one machine (or hosts that reach each other with multicast-free unicast
  discovery on loopback only), where every experience chunk must arrive. Experience,
  sample requests and priorities are RELIABLE + KEEP_ALL with resource limits: a slow
  replay service makes actors wait (back-pressure) instead of losing data. RELIABLE with
  KEEP_LAST is NOT lossless in Fast DDS 2.9: a slow reader silently loses samples. Sample
  replies are KEEP_LAST all the same, with a depth the request protocol cannot outrun (see
  ddsrl.reply.writer).

  Transport: shared memory between processes on this host (fast, no copies through the
  kernel) plus UDPv4 restricted to 127.0.0.1 for discovery and as the fallback. Discovery
  is unicast to 127.0.0.1 (initial peers), so nothing leaves the machine and no multicast is
  needed. To span hosts use multihost.xml.

  Copy this file and edit it to tune; `ddsrl bench transport` with the qos option measures the result.
  Every profile name below is required (ddsrl checks them on start-up and names any missing).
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
        <!-- Socket buffers of 4 MiB (the kernel caps them at net.core.[rw]mem_max): a learner
             group's gradient (hundreds of KB) over UDP, the one transport of a restarted
             process, no longer overflows the default 208 KiB and waits for its repair. -->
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

    <!-- Experience (actor -> replay): lossless. max_samples is the writer's chunks in flight:
         more absorbs bursts, fewer bounds memory and how far an actor can run ahead of the
         replay's rate limiter (stale experience and a misleading step count). A full
         history blocks write() for max_blocking_time, after which ddsrl retries.
         Timing: a chunk leaves the writer's history only when the reader acknowledges it,
         which the reader does in answer to a heartbeat. Fast DDS's defaults (heartbeats every
         3 s, piggybacked on data as the history fills; answers delayed 5 ms on both sides)
         leave small chunks waiting for acknowledgements: 4 writers moved 5.3 k CartPole DQN
         chunks/s into the replay process (`ddsrl bench transport`). Answering at once (here
         and the reader's heartbeatResponseDelay) and a heartbeat every 20 ms: about 26 k.
         The cost is one small acknowledgement per heartbeat, nothing while idle. -->
    <data_writer profile_name="ddsrl.experience.writer">
      <topic>
        <historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos>
          <max_samples>16</max_samples>
          <max_instances>1</max_instances>
          <max_samples_per_instance>16</max_samples_per_instance>
          <allocated_samples>8</allocated_samples>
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
    <!-- The replay's reader: room for several chunks from every actor (4 actors x 16). -->
    <data_reader profile_name="ddsrl.experience.reader">
      <topic>
        <historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos>
          <max_samples>64</max_samples>
          <max_instances>1</max_instances>
          <max_samples_per_instance>64</max_samples_per_instance>
          <allocated_samples>16</allocated_samples>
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
