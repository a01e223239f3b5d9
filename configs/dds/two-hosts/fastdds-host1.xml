<?xml version="1.0" encoding="UTF-8"?>
<!-- RHID Fast DDS profile for host 1 of a two-host example (host 1: 192.168.77.1, host 2:
     192.168.77.2; docs/processes.md, "Several hosts"). A UDPv4 transport on this host's
     address only replaces the builtin transports (no shared memory, no other interface);
     unicast and metatraffic locators are this address (which removes the multicast discovery
     locator); the initial peers are both hosts, probed for participant ids 0..19. For another
     network, change the addresses (and add a locator per host to initialPeersList). -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>rhid_udp_host</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>192.168.77.1</address>
        </interfaceWhiteList>
        <maxInitialPeersRange>20</maxInitialPeersRange>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="rhid_participant" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>rhid_udp_host</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <defaultUnicastLocatorList>
          <locator>
            <udpv4>
              <address>192.168.77.1</address>
            </udpv4>
          </locator>
        </defaultUnicastLocatorList>
        <builtin>
          <metatrafficUnicastLocatorList>
            <locator>
              <udpv4>
                <address>192.168.77.1</address>
              </udpv4>
            </locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator>
              <udpv4>
                <address>192.168.77.1</address>
              </udpv4>
            </locator>
            <locator>
              <udpv4>
                <address>192.168.77.2</address>
              </udpv4>
            </locator>
          </initialPeersList>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
