// What the generated types (idl/armtwin.idl through fastddsgen) take from
// the wire: no count a sample declares makes them allocate more than the
// sample's own bytes can fill. A sequence count is read before its
// elements; the deserializer must check it against the bytes left before it
// allocates, or one small sample from any participant asks a reader for
// gigabytes (fastddsgen 2.x's code for a sequence of bounded strings did:
// `EpisodeReset.undisturbed_except` as `sequence<string<64>, 8>` resized to
// the declared count, 4 294 967 295 entries of 72 bytes; found by
// fuzz/twin_samples_fuzzer.cc). In-process, no participant.

#include <cstdint>
#include <cstring>
#include <exception>
#include <new>
#include <string>
#include <vector>

#include <fastcdr/exceptions/Exception.h>
#include <fastdds/rtps/common/SerializedPayload.h>
#include <gtest/gtest.h>

#include "idl/armtwinPubSubTypes.h"

namespace armtwin::msg {
namespace {

using eprosima::fastrtps::rtps::SerializedPayload_t;

template <typename PubSubType, typename T>
std::vector<unsigned char> Serialize(T sample) {
  PubSubType type;
  SerializedPayload_t payload(type.getSerializedSizeProvider(&sample)());
  EXPECT_TRUE(type.serialize(&sample, &payload));
  return {payload.data, payload.data + payload.length};
}

// Every 4-byte word of `sample`'s serialization after the encapsulation
// header, in turn, set to a count of 2^32 - 1 (and to 2^31, for a reader
// that takes it as signed), then deserialized by the generated type support
// as a reader does. It may refuse the bytes (false, or Fast CDR's
// exception, which the DDS layer's GuardedType turns into a dropped
// sample); an allocation failure or any standard exception is a finding.
template <typename PubSubType, typename T>
void NoCountAllocatesPastTheSample(const T& sample, const std::string& name) {
  const std::vector<unsigned char> whole = Serialize<PubSubType>(sample);
  ASSERT_GT(whole.size(), 8u) << name;
  int refused = 0;
  for (std::size_t at = 4; at + 4 <= whole.size(); at += 4) {
    for (const std::uint32_t count : {0xffffffffu, 0x80000000u}) {
      std::vector<unsigned char> bytes = whole;
      std::memcpy(bytes.data() + at, &count, 4);  // host order; 2^32 - 1 reads the same in either
      SerializedPayload_t payload(static_cast<std::uint32_t>(bytes.size()));
      std::memcpy(payload.data, bytes.data(), bytes.size());
      payload.length = static_cast<std::uint32_t>(bytes.size());
      PubSubType type;
      T out;
      try {
        if (!type.deserialize(&payload, &out)) ++refused;
      } catch (const eprosima::fastcdr::exception::Exception&) {
        ++refused;
      } catch (const std::bad_alloc&) {
        ADD_FAILURE() << name << ": a count of " << count << " at byte " << at << " of " << bytes.size()
                      << " made deserialize allocate past the sample (std::bad_alloc)";
      } catch (const std::exception& e) {
        ADD_FAILURE() << name << ": a count of " << count << " at byte " << at << " threw " << e.what();
      }
    }
  }
  // The words that are counts or string lengths are refused: the check ran.
  EXPECT_GT(refused, 0) << name;
}

HeldDisturbance Held(const std::string& id) {
  HeldDisturbance held;
  held.profile().twin_id("arm0");
  held.profile().disturbance_id(id);
  held.publisher("disturbance_service:arm0");
  return held;
}

TEST(WireTypesTest, NoDeclaredCountMakesAReaderAllocatePastTheSample) {
  JointCommand command;
  command.twin_id("arm0");
  NoCountAllocatesPastTheSample<JointCommandPubSubType>(command, "JointCommand");

  JointState state;
  state.twin_id("arm0");
  NoCountAllocatesPastTheSample<JointStatePubSubType>(state, "JointState");

  EpisodeReset reset;
  reset.twin_id("arm0");
  reset.undisturbed(true);
  NoCountAllocatesPastTheSample<EpisodeResetPubSubType>(reset, "EpisodeReset, no ids");
  reset.undisturbed_except({"training_load1", "training_load2"});
  NoCountAllocatesPastTheSample<EpisodeResetPubSubType>(reset, "EpisodeReset, two ids");

  Disturbance disturbance;
  disturbance.twin_id("arm0");
  disturbance.disturbance_id("load");
  NoCountAllocatesPastTheSample<DisturbancePubSubType>(disturbance, "Disturbance");

  ServiceStatus status;
  status.twin_id("arm0");
  status.service("twin_service");
  NoCountAllocatesPastTheSample<ServiceStatusPubSubType>(status, "ServiceStatus, none held");
  status.held_disturbances({Held("load"), Held("kick")});
  NoCountAllocatesPastTheSample<ServiceStatusPubSubType>(status, "ServiceStatus, two held");

  EpisodeMetrics metrics;
  metrics.twin_id("arm0");
  NoCountAllocatesPastTheSample<EpisodeMetricsPubSubType>(metrics, "EpisodeMetrics");

  TrackingReference reference;
  reference.twin_id("arm0");
  reference.trajectory("helix3d");
  reference.p_desired({0.1, 0.2, 0.3, 0.1, 0.2, 0.4});
  NoCountAllocatesPastTheSample<TrackingReferencePubSubType>(reference, "TrackingReference");
}

}  // namespace
}  // namespace armtwin::msg
