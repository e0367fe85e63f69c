<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS configuration of the tests and of local runs: loopback only,
     no multicast (lo has none here), unicast discovery to 127.0.0.1 and
     enough participant indices for the runtime, the clients and the tests.
     Used through CYCLONEDDS_URI=file://<this file> (runtime.yaml
     dds.config_path; harness/svsdp/dds_client.py). Give every test run a
     domain id of its own so that parallel runs do not see each other. -->
<CycloneDDS><Domain id="any">
  <General><Interfaces><NetworkInterface name="lo"/></Interfaces>
    <AllowMulticast>false</AllowMulticast></General>
  <Discovery><Peers><Peer address="127.0.0.1"/></Peers>
    <ParticipantIndex>auto</ParticipantIndex>
    <MaxAutoParticipantIndex>32</MaxAutoParticipantIndex></Discovery>
</Domain></CycloneDDS>
