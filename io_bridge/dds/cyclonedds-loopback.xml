<?xml version="1.0" encoding="UTF-8"?>
<!-- HEHPA-HIL: Cyclone DDS on the loopback interface only. hehpa-emu and hehpa-ctrl use this
     configuration (compiled in) unless their dds-config option or CYCLONEDDS_URI names another; the tests run
     under it. Nothing leaves the machine: the only interface is lo, there is no multicast, and
     discovery asks the fixed peer 127.0.0.1 (participant indices 0..31, one UDP port pair each).
     For a real network, copy this file, put the bench's interface in NetworkInterface (name or
     address), allow multicast (or list the peers' addresses), and give its path to the dds-config
     option of both programs (or as file://PATH in CYCLONEDDS_URI). -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>31</MaxAutoParticipantIndex>
      <Peers>
        <Peer Address="127.0.0.1"/>
      </Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
