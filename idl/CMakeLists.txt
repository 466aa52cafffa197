# The IDL of the whole system, generated at build time into build/idl/generated/vsearch/msg.
# Only DDS adapters (service nodes, common/bus) link vsearch_msgs; algorithms never do.
vsearch_idl_generate(TARGET vsearch_msgs IDL_FILES
  common.idl robot.idl sensing.idl world_map.idl planning.idl recognition.idl mission.idl)
