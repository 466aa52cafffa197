// RawType: serialized payloads kept and written back as they are (see raw_type.hpp).
#include "vsearch/record/raw_type.hpp"

namespace vsearch::record {

namespace rtps = eprosima::fastrtps::rtps;

RawType::RawType(const std::string& type_name) {
  setName(type_name.c_str());
  m_typeSize = 64 * 1024;  // an initial size: endpoints use realloc / dynamic memory policies
  m_isGetKeyDefined = false;
  auto_fill_type_object(false);
  auto_fill_type_information(false);
}

bool RawType::serialize(void* data, rtps::SerializedPayload_t* payload) {
  const auto& s = *static_cast<RawSample*>(data);
  if (s.bytes.size() < 4 || s.bytes.size() > payload->max_size) return false;
  std::memcpy(payload->data, s.bytes.data(), s.bytes.size());
  payload->length = static_cast<std::uint32_t>(s.bytes.size());
  payload->encapsulation = s.bytes[1] == 0 ? CDR_BE : CDR_LE;  // RTPS 10.5: 0x0000 CDR_BE, 0x0001 CDR_LE
  return true;
}

bool RawType::deserialize(rtps::SerializedPayload_t* payload, void* data) {
  auto& s = *static_cast<RawSample*>(data);
  s.bytes.assign(payload->data, payload->data + payload->length);
  return true;
}

std::function<std::uint32_t()> RawType::getSerializedSizeProvider(void* data) {
  return [data]() { return static_cast<std::uint32_t>(static_cast<RawSample*>(data)->bytes.size()); };
}

void* RawType::createData() { return new RawSample(); }
void RawType::deleteData(void* data) { delete static_cast<RawSample*>(data); }
bool RawType::getKey(void*, rtps::InstanceHandle_t*, bool) { return false; }

}  // namespace vsearch::record
