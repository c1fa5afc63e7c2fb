// The two librealsense message types Debian ships no headers for (diagnostic_msgs/KeyValue,
// realsense_msgs/StreamInfo), declared to ROS serialization with the MD5 sums and definitions
// librealsense records (read off a real recording's connection headers). Private to src/capture.
#pragma once

#include <ros/message_traits.h>
#include <ros/serialization.h>

#include <cstdint>
#include <string>

namespace facereg::rsmsg {

struct KeyValue {
  std::string key, value;
};

struct StreamInfo {
  uint32_t fps = 0;
  std::string encoding;
  uint8_t is_recommended = 0;
};

}  // namespace facereg::rsmsg

namespace ros {
namespace message_traits {

#define FACEREG_ROS_MESSAGE_TRAITS(Type, md5, name, definition) \
  template <>                                                   \
  struct MD5Sum<Type> {                                         \
    static const char* value() { return md5; }                  \
    static const char* value(const Type&) { return value(); }   \
  };                                                            \
  template <>                                                   \
  struct DataType<Type> {                                       \
    static const char* value() { return name; }                 \
    static const char* value(const Type&) { return value(); }   \
  };                                                            \
  template <>                                                   \
  struct Definition<Type> {                                     \
    static const char* value() { return definition; }           \
    static const char* value(const Type&) { return value(); }   \
  };

FACEREG_ROS_MESSAGE_TRAITS(facereg::rsmsg::KeyValue, "cf57fdc6617a881a88c16e768132149c", "diagnostic_msgs/KeyValue",
                           "string key # what to label this value when viewing\nstring value # a value to track over time\n")
FACEREG_ROS_MESSAGE_TRAITS(facereg::rsmsg::StreamInfo, "311d7e24eac31bb87271d041bf70ff7d", "realsense_msgs/StreamInfo",
                           "uint32 fps\nstring encoding\nbool is_recommended\n")
#undef FACEREG_ROS_MESSAGE_TRAITS

}  // namespace message_traits

namespace serialization {

#define FACEREG_ROS_SERIALIZER(Type, fields)           \
  template <>                                          \
  struct Serializer<Type> {                            \
    template <typename Stream, typename T>             \
    inline static void allInOne(Stream& stream, T m) { \
      fields;                                          \
    }                                                  \
    ROS_DECLARE_ALLINONE_SERIALIZER                    \
  };

FACEREG_ROS_SERIALIZER(facereg::rsmsg::KeyValue, stream.next(m.key); stream.next(m.value))
FACEREG_ROS_SERIALIZER(facereg::rsmsg::StreamInfo, stream.next(m.fps); stream.next(m.encoding); stream.next(m.is_recommended))
#undef FACEREG_ROS_SERIALIZER

}  // namespace serialization
}  // namespace ros
