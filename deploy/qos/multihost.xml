<?xml version="1.0" encoding="UTF-8"?>
<!--
  multihost.xml: one fleet across several hosts.

  For: actors on other machines than the replay and learner. Discovery goes through a Fast DDS
  discovery server (no multicast, which many networks drop): start one on any host,
    fast-discovery-server -i 0 -l ADDRESS -p 11811
  edit ADDRESS into the RemoteServer locator below, and start the roles on every host with
    ddsrl replay|learner|actor CONFIG   with the options qos (this file), run (one name for
                                        the whole fleet), domain (one id) and, for actors, index
  (`ddsrl launch` with this file as its qos option runs a whole fleet on one host the same way).
  Data flows directly between the processes over UDP (shared memory between the processes of
  one host). QoS as in default.xml: lossless experience with back-pressure.

  Trade-offs: UDP across hosts is slower and less predictable than shared memory; the discovery
  server is a single point for joining (not for data: a running fleet keeps going while it is
  down, new processes cannot join).
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <!-- Shared memory still carries traffic between the processes on each host. -->
      <transport_descriptor>
        <transport_id>ddsrl_shm</transport_id>
        <type>SHM</type>
        <segment_size>4194304</segment_size>
      </transport_descriptor>
      <!-- UDPv4 on every interface: hosts reach each other. To pin the fleet to one network,
           add <interfaceWhiteList><address>10.0.0.5</address></interfaceWhiteList>. -->
      <transport_descriptor>
        <transport_id>ddsrl_udp</transport_id>
        <type>UDPv4</type>
        <!-- 4 MiB socket buffers (capped by net.core.[rw]mem_max): see default.xml. -->
        <sendBufferSize>4194304</sendBufferSize>
        <receiveBufferSize>4194304</receiveBufferSize>
      </transport_descriptor>
    </transport_descriptors>

    <participant profile_name="ddsrl.participant">
      <rtps>
        <userTransports>
          <transport_id>ddsrl_shm</transport_id>
          <transport_id>ddsrl_udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <discovery_config>
            <!-- Every process is a client of one discovery server; EDIT the address below
                 to the host that runs `fast-discovery-server -i 0 -l ADDRESS -p 11811`
                 (server id 0 has the prefix below). No multicast is needed anywhere. -->
            <discoveryProtocol>CLIENT</discoveryProtocol>
            <discoveryServersList>
              <RemoteServer prefix="44.53.00.5f.45.50.52.4f.53.49.4d.41">
                <metatrafficUnicastLocatorList>
                  <locator>
                    <udpv4>
                      <address>127.0.0.1</address>
                      <port>11811</port>
                    </udpv4>
                  </locator>
                </metatrafficUnicastLocatorList>
              </RemoteServer>
            </discoveryServersList>
            <!-- Networks drop packets and hosts stall: a longer lease than on one machine. -->
            <leaseDuration><sec>20</sec></leaseDuration>
            <leaseAnnouncement><sec>3</sec></leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>

    <!-- Experience (actor -> replay): lossless. max_samples is the writer's chunks in flight:
         more absorbs bursts, fewer bounds memory and how far an actor can run ahead of the
         replay's rate limiter (stale experience and a misleading step count). A full
         history blocks write() for max_blocking_time, after which ddsrl retries. -->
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
      <!-- Networks drop packets: a lost sample is repaired after the writer's next heartbeat
           and the reader's NACK, so the heartbeat period bounds a repair (Fast DDS's default,
           3 s, let a KEEP_ALL writer fill its history and block for seconds at each loss). -->
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>50000000</nanosec></heartbeatPeriod>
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
      <!-- Heartbeats every 50 ms, NACKs answered at once (see the experience writer). -->
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>50000000</nanosec></heartbeatPeriod>
        <nackResponseDelay><sec>0</sec><nanosec>0</nanosec></nackResponseDelay>
      </times>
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
      <!-- Heartbeats every 50 ms, NACKs answered at once (see the experience writer). -->
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>50000000</nanosec></heartbeatPeriod>
        <nackResponseDelay><sec>0</sec><nanosec>0</nanosec></nackResponseDelay>
      </times>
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
    <data_writer profile_name="ddsrl.reply.writer">
      <topic><historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos><max_samples>64</max_samples><max_instances>1</max_instances>
          <max_samples_per_instance>64</max_samples_per_instance></resourceLimitsQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind>
          <max_blocking_time><nanosec>100000000</nanosec></max_blocking_time></reliability>
      </qos>
      <!-- Heartbeats every 50 ms, NACKs answered at once (see the experience writer). -->
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>50000000</nanosec></heartbeatPeriod>
        <nackResponseDelay><sec>0</sec><nanosec>0</nanosec></nackResponseDelay>
      </times>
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
      <!-- Heartbeats every 50 ms, NACKs answered at once (see the experience writer). -->
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>50000000</nanosec></heartbeatPeriod>
        <nackResponseDelay><sec>0</sec><nanosec>0</nanosec></nackResponseDelay>
      </times>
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
      <!-- Heartbeats every 50 ms, NACKs answered at once (see the experience writer). -->
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>50000000</nanosec></heartbeatPeriod>
        <nackResponseDelay><sec>0</sec><nanosec>0</nanosec></nackResponseDelay>
      </times>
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
