<?xml version="1.0" encoding="UTF-8" ?>
<!-- The mission container's participant profile in deploy/docker/docker-compose.discovery-server.yml:
     a Fast DDS 2.9 discovery-server SUPER_CLIENT of the discovery container (172.29.56.2:11811).
     Why: a CLIENT hears from the server only about the endpoints that match its own, and the
     mission's recorder (`vsearch record`, started by `vsearch explore`) finds the topics to record
     by discovering the writers: as a CLIENT it found none ("recorded 0 messages on 0 topics", an
     empty mission.mcap). A SUPER_CLIENT hears about every participant and endpoint the server knows.
     Otherwise the same as vsearch_discovery_client_compose (deploy/qos/vsearch_discovery_client.xml):
     transport vsearch_udp, lease 3 s announced every 1 s. Load it AFTER deploy/qos/vsearch_profiles.xml
     (the transport descriptor is referenced, not declared again):
       VSEARCH_QOS_PROFILES=/opt/vsearch/deploy/qos/vsearch_profiles.xml:/opt/vsearch/deploy/docker/vsearch_discovery_superclient.xml
       VSEARCH_PARTICIPANT_PROFILE=vsearch_discovery_superclient_compose
     The server's address is fixed here as in the compose file: change both together. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <participant profile_name="vsearch_discovery_superclient_compose">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>vsearch_udp</transport_id>
        </userTransports>
        <builtin>
          <discovery_config>
            <discoveryProtocol>SUPER_CLIENT</discoveryProtocol>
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
