// Parameter writes are typed and range-checked before anything changes.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "protocol/protocol.hpp"

namespace {

using namespace tjc::protocol;

ParamWrite write(ParamId id, ParamType type, uint32_t bits) {
  ParamWrite w;
  w.param_id = static_cast<uint16_t>(id);
  w.type = type;
  w.value = bits;
  return w;
}

TEST(Parameters, TableIsSortedUniqueAndFindable) {
  for (std::size_t i = 0; i < kParameters.size(); ++i) {
    if (i > 0) {
      EXPECT_LT(kParameters[i - 1].id, kParameters[i].id);
    }
    EXPECT_EQ(find_parameter(kParameters[i].id), &kParameters[i]);
    EXPECT_LE(kParameters[i].min, kParameters[i].max) << kParameters[i].name;
  }
  EXPECT_EQ(find_parameter(0), nullptr);
  EXPECT_EQ(find_parameter(0xFFFF), nullptr);
}

TEST(Parameters, WritesAreCheckedForIdAccessTypeAndRange) {
  EXPECT_EQ(check_param_write(write(ParamId::node_id, ParamType::uint8, 5)), ParamStatus::ok);
  EXPECT_EQ(check_param_write(write(ParamId::node_id, ParamType::uint8, 0)),
            ParamStatus::out_of_range);
  EXPECT_EQ(check_param_write(write(ParamId::node_id, ParamType::uint8, 64)),
            ParamStatus::out_of_range);
  EXPECT_EQ(check_param_write(write(ParamId::node_id, ParamType::uint8, 0x100u | 5u)),
            ParamStatus::out_of_range);  // bits beyond the type's width
  EXPECT_EQ(check_param_write(write(ParamId::node_id, ParamType::uint16, 5)),
            ParamStatus::type_mismatch);
  EXPECT_EQ(check_param_write(write(ParamId::firmware_version, ParamType::uint32, 1)),
            ParamStatus::read_only);
  ParamWrite unknown = write(ParamId::node_id, ParamType::uint8, 1);
  unknown.param_id = 9999;
  EXPECT_EQ(check_param_write(unknown), ParamStatus::unknown_param);

  const auto f = [](float v) { return write(ParamId::pi_kp, ParamType::float32, param_bits(v)); };
  EXPECT_EQ(check_param_write(f(0.0109f)), ParamStatus::ok);
  EXPECT_EQ(check_param_write(f(0.0f)), ParamStatus::ok);
  EXPECT_EQ(check_param_write(f(100.0f)), ParamStatus::ok);
  EXPECT_EQ(check_param_write(f(-0.001f)), ParamStatus::out_of_range);
  EXPECT_EQ(check_param_write(f(100.001f)), ParamStatus::out_of_range);
  EXPECT_EQ(check_param_write(f(std::numeric_limits<float>::quiet_NaN())),
            ParamStatus::out_of_range);
  EXPECT_EQ(check_param_write(f(std::numeric_limits<float>::infinity())),
            ParamStatus::out_of_range);
  // The float nearest a non-representable min passes (0.001 is not a float).
  EXPECT_EQ(check_param_write(
                write(ParamId::torque_ref_limit_nm, ParamType::float32, param_bits(0.001f))),
            ParamStatus::ok);

  const auto i = [](int32_t v) {
    return write(ParamId::torque_sensor_offset_code, ParamType::int32, param_bits(v));
  };
  EXPECT_EQ(check_param_write(i(-8388608)), ParamStatus::ok);
  EXPECT_EQ(check_param_write(i(-8388609)), ParamStatus::out_of_range);
  EXPECT_EQ(check_param_write(i(8388607)), ParamStatus::ok);

  EXPECT_EQ(check_param_write(write(ParamId::raw_stream, ParamType::boolean, 1)), ParamStatus::ok);
  EXPECT_EQ(check_param_write(write(ParamId::raw_stream, ParamType::boolean, 2)),
            ParamStatus::out_of_range);
}

TEST(Parameters, ValuesConvertBothWays) {
  EXPECT_EQ(param_float(param_bits(-1.25f)), -1.25f);
  EXPECT_EQ(param_int(param_bits(int32_t{-7})), -7);
  EXPECT_EQ(param_bits(true), 1u);
  EXPECT_EQ(param_value(ParamType::int32, param_bits(int32_t{-3})), -3.0);
  EXPECT_EQ(param_value(ParamType::uint32, 0xFFFFFFFFu), 4294967295.0);
  EXPECT_TRUE(std::isnan(param_value(ParamType::float32, 0x7FC00000u)));
  // A param_write survives the wire.
  ParamWrite w = write(ParamId::dob_filter_time_constant_s, ParamType::float32, param_bits(0.003f));
  std::array<uint8_t, 7> buf{};
  ASSERT_EQ(encode(w, buf, false, nullptr), EncodeStatus::ok);
  ParamWrite out;
  ASSERT_EQ(decode(buf, &out), DecodeStatus::ok);
  EXPECT_TRUE(out == w);
  EXPECT_EQ(param_float(out.value), 0.003f);
  EXPECT_EQ(check_param_write(out), ParamStatus::ok);
}

}  // namespace
