<?xml version="1.0" encoding="UTF-8" ?>
<!--
  cyclonedds.xml - the Cyclone DDS configuration every probed participant uses
  (the daemon, the built-in simulator, probesim, the tests).  It pins DDS to
  the loopback interface: no multicast, unicast discovery with 127.0.0.1 as
  the only peer.  The binaries embed this file; CYCLONEDDS_URI overrides it.
  For a rig on another host, probed and probesim replace the
  NetworkInterface and the Peers below (--dds-interface, --dds-peer; keep
  both elements as they are written here): see protocol-defs/README.md,
  "Network configuration".
-->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface address="127.0.0.1"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
      <MaxMessageSize>65500B</MaxMessageSize>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <!-- a participant killed without a goodbye is forgotten after 2 s -->
      <LeaseDuration>2s</LeaseDuration>
      <MaxAutoParticipantIndex>60</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1"/>
      </Peers>
    </Discovery>
    <Internal>
      <SocketReceiveBufferSize min="1MB"/>
    </Internal>
  </Domain>
</CycloneDDS>
