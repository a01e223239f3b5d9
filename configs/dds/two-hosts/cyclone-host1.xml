<?xml version="1.0" encoding="UTF-8"?>
<!-- RHID Cyclone DDS configuration for host 1 of a two-host example (host 1: 192.168.77.1,
     host 2: 192.168.77.2; docs/processes.md, "Several hosts"). Unicast UDP on this host's
     address only, no multicast, no shared memory; discovery probes both hosts for participant
     indices 0..20. For another network, change the addresses (and add a Peer per host). -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface address="192.168.77.1"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>20</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="192.168.77.1"/>
        <Peer address="192.168.77.2"/>
      </Peers>
    </Discovery>
    <SharedMemory>
      <Enable>false</Enable>
    </SharedMemory>
  </Domain>
</CycloneDDS>
