#pragma once

/// @file
/// The content filter on the twin id (docs/protocol.md, "Filtering"): its
/// class and expression, its check of a serialized sample, and the factory
/// every Participant registers.

#include <cstdint>
#include <string>

#include <fastdds/dds/topic/IContentFilterFactory.hpp>

namespace armtwin::services {

/// Content filtering on the twin id (docs/protocol.md, "Filtering"). A
/// reader of one twin's samples (Reader with `only_twin`) reads a
/// ContentFilteredTopic of filter class kTwinFilterClass with expression
/// kTwinFilterExpression and one parameter, the id in single quotes. Every
/// Participant registers the class, so an armtwin writer evaluates the filter
/// on its side and does not send a sample to a reader whose filter rejects
/// it; with any other writer (another vendor's, which knows no such class,
/// or one already filtering for kFilteredReadersPerWriter readers) the
/// reader evaluates it on arrival, before the sample enters its history.
/// The check reads the leading twin id of the serialized sample in place
/// (SampleMayBeForTwin): Fast DDS's own "DDSSQL" filter would deserialise
/// every sample into a DynamicData for every filtered reader, and needs
/// the types' TypeObjects, which armtwin does not generate.
inline constexpr char kTwinFilterClass[] = "ARMTWIN_TWIN_ID";
inline constexpr char kTwinFilterExpression[] = "twin_id = %0";
/// Filtered readers a writer filters for on its own side: every twin of a
/// domain of 256 (the QoS profiles' size). Fast DDS's default is 32, and a
/// reader past it is filtered on arrival instead. Fast DDS 2.9 has no XML
/// form of it (writer_resource_limits.reader_filters_allocation): every
/// writer Participant creates gets it.
inline constexpr int kFilteredReadersPerWriter = 256;

/// The filter's test of one serialized sample (`data`, `length`: the CDR
/// payload with its 4-byte encapsulation header): false when the sample's
/// leading string, the twin id of every armtwin type, is not `twin_id`.
/// A sample it cannot read (an encoding other than plain or delimited
/// XCDR1/XCDR2, or too short) is let through: the reader's owner compares
/// the id of what it takes all the same.
bool SampleMayBeForTwin(const unsigned char* data, std::uint32_t length, const std::string& twin_id);

/// The factory of kTwinFilterClass's filters, shared by every participant
/// and never destroyed (Fast DDS may release a writer's filters for its
/// remote readers as late as the participant's deletion).
eprosima::fastdds::dds::IContentFilterFactory& TwinFilterFactory();

}  // namespace armtwin::services
