<?xml version="1.0" encoding="UTF-8"?>
<!-- RHID default Cyclone DDS configuration: this host only.
     Every packet goes to 127.0.0.1: UDP unicast on the loopback interface, no multicast,
     no shared memory. Discovery probes 127.0.0.1 for participant indices 0..20, which covers
     every participant of the host (both vendors share the RTPS port space:
     7400 + 250 * domain + 10 + 2 * index). Compiled into the DDS layer as its default;
     a process on several hosts passes another file instead (e.g. with a real interface and
     the other hosts as peers). -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface address="127.0.0.1"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>20</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1"/>
      </Peers>
    </Discovery>
    <Internal>
      <!-- How long deleting a writer waits for readers to acknowledge its data (default 1 s, per
           writer, one after the other). On this host live readers answer within milliseconds,
           and the processes wait for the acknowledgments that matter (the final SimClock and
           status) before they delete anything; a dead reader (a killed peer, until its lease
           ends) held an agent's exit for 2 s. -->
      <WriterLingerDuration>0.1 s</WriterLingerDuration>
    </Internal>
    <SharedMemory>
      <Enable>false</Enable>
    </SharedMemory>
  </Domain>
</CycloneDDS>
