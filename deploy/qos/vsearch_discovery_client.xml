<?xml version="1.0" encoding="UTF-8" ?>
<!-- vsearch participant profiles for Fast DDS 2.9 discovery-server CLIENTS, for networks without
     multicast (deploy/README.md). Load this file AFTER vsearch_profiles.xml, which holds the
     endpoint profiles and the transport descriptor referenced here:
       VSEARCH_QOS_PROFILES=deploy/qos/vsearch_profiles.xml:deploy/qos/vsearch_discovery_client.xml
       VSEARCH_PARTICIPANT_PROFILE=vsearch_discovery_client
     Same transport (vsearch_udp: UDPv4 only, 4 MB buffers) and lease (3 s, announced every 1 s) as
     vsearch_participant; only the discovery differs. The transport is referenced, not re-declared:
     Fast DDS 2.9 resolves <transport_id> against every file loaded before, and a second
     declaration of the same id is an XMLPARSER error ("There is other transport with the same id").
     Fast DDS 2.9 XML has no variables: the server's address is fixed per profile.
       vsearch_discovery_client          server at 127.0.0.1:11811 (one machine; tests/deploy copies
                                         this file with the port it picked)
       vsearch_discovery_client_compose  server at 172.29.56.2:11811, the discovery container's fixed
                                         address in deploy/docker/docker-compose.discovery-server.yml
     For other hosts copy a profile, give it a name of its own and the server's address.
     The server is `fast-discovery-server -i 0 -l ADDRESS -p 11811`: server id 0 has the GUID
     prefix 44.53.00.5f.45.50.52.4f.53.49.4d.41 (the id is the third byte). A client talks to the
     server only (no multicast): without the server it discovers nobody. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <participant profile_name="vsearch_discovery_client">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>vsearch_udp</transport_id>
        </userTransports>
        <builtin>
          <discovery_config>
            <discoveryProtocol>CLIENT</discoveryProtocol>
            <discoveryServersList>
              <RemoteServer prefix="44.53.00.5f.45.50.52.4f.53.49.4d.41">
                <metatrafficUnicastLocatorList>
                  <locator><udpv4><address>127.0.0.1</address><port>11811</port></udpv4></locator>
                </metatrafficUnicastLocatorList>
              </RemoteServer>
            </discoveryServersList>
            <!-- how often a client pings a server it has not met yet (default 450 ms) -->
            <clientAnnouncementPeriod><sec>0</sec><nanosec>100000000</nanosec></clientAnnouncementPeriod>
            <leaseDuration><sec>3</sec></leaseDuration>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>

    <participant profile_name="vsearch_discovery_client_compose">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>vsearch_udp</transport_id>
        </userTransports>
        <builtin>
          <discovery_config>
            <discoveryProtocol>CLIENT</discoveryProtocol>
            <discoveryServersList>
              <RemoteServer prefix="44.53.00.5f.45.50.52.4f.53.49.4d.41">
                <metatrafficUnicastLocatorList>
                  <locator><udpv4><address>172.29.56.2</address><port>11811</port></udpv4></locator>
                </metatrafficUnicastLocatorList>
              </RemoteServer>
            </discoveryServersList>
            <clientAnnouncementPeriod><sec>0</sec><nanosec>100000000</nanosec></clientAnnouncementPeriod>
            <leaseDuration><sec>3</sec></leaseDuration>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
