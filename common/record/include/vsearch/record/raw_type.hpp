// A DDS type that carries a sample's serialized payload as it is (CDR, with its 4-byte
// encapsulation header), registered under another type's exact name: the recorder reads any
// topic with it and the replayer writes recorded bytes back (DDS_NOTES, "Recording": DynamicTypes
// in Fast DDS 2.9 cannot rebuild our types from discovery). vsearch's types have no keys, so one
// instance per topic; subscribers deserialize with their generated types.
#pragma once

#include <fastdds/dds/topic/TopicDataType.hpp>
#include <fastdds/rtps/common/SerializedPayload.h>

#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

namespace vsearch::record {

struct RawSample {
  std::vector<std::uint8_t> bytes;  // encapsulation header + CDR body
};

class RawType : public eprosima::fastdds::dds::TopicDataType {
 public:
  // type_name: the DDS type name the remote endpoints use (e.g. "vsearch::msg::RobotState").
  explicit RawType(const std::string& type_name);
  bool serialize(void* data, eprosima::fastrtps::rtps::SerializedPayload_t* payload) override;
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override;
  std::function<std::uint32_t()> getSerializedSizeProvider(void* data) override;
  void* createData() override;
  void deleteData(void* data) override;
  bool getKey(void* data, eprosima::fastrtps::rtps::InstanceHandle_t* handle, bool force_md5) override;
};

// The typed message in recorded bytes (a generated PubSubType); throws std::runtime_error when
// they do not deserialize.
template <typename PubSubT>
typename PubSubT::type decode(const std::vector<std::uint8_t>& bytes) {
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(bytes.size()));
  if (!bytes.empty()) std::memcpy(payload.data, bytes.data(), bytes.size());
  payload.length = static_cast<std::uint32_t>(bytes.size());
  typename PubSubT::type m;
  PubSubT t;
  if (!t.deserialize(&payload, &m)) throw std::runtime_error("recorded sample does not deserialize as " + std::string(t.getName()));
  return m;
}

// The bytes a writer of that generated type puts on the wire for m (what the recorder keeps).
template <typename PubSubT>
std::vector<std::uint8_t> encode(const typename PubSubT::type& m) {
  PubSubT t;
  auto* data = const_cast<typename PubSubT::type*>(&m);
  eprosima::fastrtps::rtps::SerializedPayload_t payload(t.getSerializedSizeProvider(data)());
  if (!t.serialize(data, &payload)) throw std::runtime_error("cannot serialize a " + std::string(t.getName()));
  return std::vector<std::uint8_t>(payload.data, payload.data + payload.length);
}

}  // namespace vsearch::record
