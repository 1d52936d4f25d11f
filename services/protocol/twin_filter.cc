#include "services/protocol/twin_filter.h"

#include <cstring>

#include <fastdds/dds/topic/IContentFilter.hpp>
#include <spdlog/spdlog.h>

namespace armtwin::services {
namespace {

namespace dds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

// Fast DDS's filter interfaces have no virtual destructor; the factory
// below deletes only the TwinFilters it made, as TwinFilters.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wnon-virtual-dtor"

// kTwinFilterClass's filter: one twin's id.
class TwinFilter final : public dds::IContentFilter {
 public:
  explicit TwinFilter(std::string twin_id) : twin_id_(std::move(twin_id)) {}
  bool evaluate(const SerializedPayload& payload, const FilterSampleInfo&, const GUID_t&) const override {
    return SampleMayBeForTwin(payload.data, payload.length, twin_id_);
  }

 private:
  std::string twin_id_;
};

// Makes TwinFilters, for this participant's own filtered topics and, on a
// writer's side, for the filtered readers it discovers (whose expression
// and parameters come from the wire: checked, never trusted).
class TwinFilterMaker final : public dds::IContentFilterFactory {
 public:
  ReturnCode_t create_content_filter(const char* filter_class_name, const char* /*type_name*/,
                                     const dds::TopicDataType* /*data_type*/, const char* filter_expression,
                                     const ParameterSeq& filter_parameters,
                                     dds::IContentFilter*& filter_instance) override {
    if (filter_class_name == nullptr || std::strcmp(filter_class_name, kTwinFilterClass) != 0) {
      return ReturnCode_t::RETCODE_BAD_PARAMETER;
    }
    // An update of the parameters alone leaves the expression out.
    if (filter_expression == nullptr ? filter_instance == nullptr
                                     : std::strcmp(filter_expression, kTwinFilterExpression) != 0) {
      spdlog::warn("content filter {}: expression '{}' is not '{}'", kTwinFilterClass,
                   filter_expression == nullptr ? "" : filter_expression, kTwinFilterExpression);
      return ReturnCode_t::RETCODE_BAD_PARAMETER;
    }
    if (filter_parameters.length() != 1 || filter_parameters[0] == nullptr) {
      spdlog::warn("content filter {}: expected one parameter, the quoted twin id", kTwinFilterClass);
      return ReturnCode_t::RETCODE_BAD_PARAMETER;
    }
    const std::string quoted = filter_parameters[0];
    if (quoted.size() < 3 || quoted.front() != '\'' || quoted.back() != '\'') {
      spdlog::warn("content filter {}: parameter {} is not a twin id in single quotes", kTwinFilterClass, quoted);
      return ReturnCode_t::RETCODE_BAD_PARAMETER;
    }
    delete static_cast<TwinFilter*>(filter_instance);
    filter_instance = new TwinFilter(quoted.substr(1, quoted.size() - 2));
    return ReturnCode_t::RETCODE_OK;
  }
  ReturnCode_t delete_content_filter(const char* /*filter_class_name*/, dds::IContentFilter* filter_instance) override {
    delete static_cast<TwinFilter*>(filter_instance);
    return ReturnCode_t::RETCODE_OK;
  }
};

#pragma GCC diagnostic pop

}  // namespace

// Shared by every participant and never destroyed: Fast DDS may release a
// writer's filters for its remote readers as late as the participant's
// deletion, whatever the order of static destruction.
eprosima::fastdds::dds::IContentFilterFactory& TwinFilterFactory() {
  static auto* factory = new TwinFilterMaker();
  return *factory;
}

namespace {

// A big-endian or little-endian 32-bit unsigned at `p`.
std::uint32_t ReadUint32(const unsigned char* p, bool little_endian) {
  if (little_endian) {
    return static_cast<std::uint32_t>(p[0]) | static_cast<std::uint32_t>(p[1]) << 8 |
           static_cast<std::uint32_t>(p[2]) << 16 | static_cast<std::uint32_t>(p[3]) << 24;
  }
  return static_cast<std::uint32_t>(p[3]) | static_cast<std::uint32_t>(p[2]) << 8 |
         static_cast<std::uint32_t>(p[1]) << 16 | static_cast<std::uint32_t>(p[0]) << 24;
}

}  // namespace

bool SampleMayBeForTwin(const unsigned char* data, std::uint32_t length, const std::string& twin_id) {
  // The encapsulation header (RTPS 2.3, 10; XTypes 1.3, 7.6.3.1.2): a
  // big-endian representation identifier, then two bytes of options.
  if (data == nullptr || length < 4) return true;
  const unsigned representation = static_cast<unsigned>(data[0]) << 8 | data[1];
  bool little_endian = false;
  std::uint32_t at = 4;
  switch (representation) {
    case 0x0000:  // CDR_BE (XCDR1, what Fast DDS 2.9 writes), and the final types' PLAIN_CDR2 below
    case 0x0006:  // CDR2_BE
      break;
    case 0x0001:  // CDR_LE
    case 0x0007:  // CDR2_LE
      little_endian = true;
      break;
    case 0x0008:  // D_CDR2_BE: an appendable type's 4-byte DHEADER first
      at = 8;
      break;
    case 0x0009:  // D_CDR2_LE
      little_endian = true;
      at = 8;
      break;
    default:  // parameter lists (mutable types) and anything else: not read here
      return true;
  }
  // A CDR string: its length with the terminating NUL, then its bytes.
  if (length < at + 4) return true;
  const std::uint32_t size = ReadUint32(data + at, little_endian);
  if (size > length - at - 4) return true;  // not a well-formed string: not judged here
  return size == twin_id.size() + 1 && std::memcmp(data + at + 4, twin_id.data(), twin_id.size()) == 0;
}

}  // namespace armtwin::services
