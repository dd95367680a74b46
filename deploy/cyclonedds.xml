<?xml version="1.0" encoding="UTF-8"?>
<!-- flotilla's Cyclone DDS configuration: loopback only, with multicast forced
     on (lo lacks IFF_MULTICAST; the kernel delivers it anyway), so that runs
     need no change to the host and never reach another machine. Each run and
     each test picks its own domain id, so they cannot hear each other.
     Use: CYCLONEDDS_URI=file://$PWD/deploy/cyclonedds.xml -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo" multicast="true"/>
      </Interfaces>
    </General>
    <!-- Participants announce themselves every second (default 30 s): a
         process stopped or starved past a peer's lease is found again at
         once when it resumes. -->
    <Discovery>
      <SPDPInterval>1s</SPDPInterval>
    </Discovery>
  </Domain>
</CycloneDDS>
