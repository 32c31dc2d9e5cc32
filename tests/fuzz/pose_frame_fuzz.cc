// Fuzz target: bytes as the PoseFrames of one StreamCorrections stream (nested or packed). The
// input is split into records (fuzz_checks.h SplitRecords), each a serialized
// footfall.v1.PoseFrame; each goes through what the stream does with it, without a server:
// Session::Prepare (DecodeFrame: decode and validate on top of the sticky settings; the
// per-character state kept across the frames), the stateful solve against the demo level
// (SolveCharacters), EncodeCorrections; then the same frame stateless, as Correct solves it.
// Every float and double of every answer must be finite (defect 2 of issue 11).
#include <google/protobuf/descriptor.h>
#include <google/protobuf/message.h>
#include <google/protobuf/stubs/logging.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <memory>

#include "footfall/v1/placement.pb.h"
#include "server/core/settings.h"
#include "server/level/demo_level.h"
#include "server/level/embree_device.h"
#include "server/level/level.h"
#include "server/service/frame_solver.h"
#include "server/service/limits.h"
#include "server/service/proto_convert.h"
#include "server/service/session.h"
#include "tests/fuzz/fuzz_checks.h"

namespace {

namespace pb = ::footfall::v1;
using google::protobuf::FieldDescriptor;
using google::protobuf::Message;
using google::protobuf::Reflection;
using namespace footfall;

struct Fixture {
  level::EmbreeDevice device{"threads=1"};
  std::shared_ptr<const level::Level> level;
  Fixture() {
    const level::MeshData mesh = level::BuildDemoLevel();
    auto built =
        level::Level::Build(device, mesh, level::AssignLayers(mesh, {}), "demo", 1, "demo");
    fuzz::Require(built.ok(), "the demo level does not build");
    level = *built;
  }
};

Fixture& TheFixture() {
  static Fixture* fixture = new Fixture();  // lives for the process (libFuzzer never returns)
  return *fixture;
}

// Aborts naming the field when any float or double in `message` (recursively) is NaN or Inf.
void RequireFinite(const Message& message) {
  const Reflection* reflection = message.GetReflection();
  std::vector<const FieldDescriptor*> fields;
  reflection->ListFields(message, &fields);
  for (const FieldDescriptor* field : fields) {
    const auto fail = [&](double value) {
      std::fprintf(stderr, "answer field %s is %f\n", field->full_name().c_str(), value);
      std::abort();
    };
    if (field->is_repeated()) {
      const int n = reflection->FieldSize(message, field);
      for (int i = 0; i < n; ++i) {
        switch (field->cpp_type()) {
          case FieldDescriptor::CPPTYPE_FLOAT:
            if (float v = reflection->GetRepeatedFloat(message, field, i); !std::isfinite(v))
              fail(v);
            break;
          case FieldDescriptor::CPPTYPE_DOUBLE:
            if (double v = reflection->GetRepeatedDouble(message, field, i); !std::isfinite(v))
              fail(v);
            break;
          case FieldDescriptor::CPPTYPE_MESSAGE:
            RequireFinite(reflection->GetRepeatedMessage(message, field, i));
            break;
          default:
            break;
        }
      }
      continue;
    }
    switch (field->cpp_type()) {
      case FieldDescriptor::CPPTYPE_FLOAT:
        if (float v = reflection->GetFloat(message, field); !std::isfinite(v)) fail(v);
        break;
      case FieldDescriptor::CPPTYPE_DOUBLE:
        if (double v = reflection->GetDouble(message, field); !std::isfinite(v)) fail(v);
        break;
      case FieldDescriptor::CPPTYPE_MESSAGE:
        RequireFinite(reflection->GetMessage(message, field));
        break;
      default:
        break;
    }
  }
}

}  // namespace

// Protobuf logs every string field that is not UTF-8; at thousands of inputs a second that
// is all a run would print.
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  google::protobuf::SetLogHandler(nullptr);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  Fixture& fixture = TheFixture();
  service::Limits limits;
  limits.max_characters_per_frame = 64;
  const core::SolverSettings defaults;
  service::Session session(defaults, limits);
  service::DecodedFrame stateless;
  pb::PoseFrame frame;
  pb::CorrectionFrame answer;
  for (std::string_view record : fuzz::SplitRecords(data, size, 8)) {
    if (!frame.ParseFromArray(record.data(), static_cast<int>(record.size()))) continue;
    if (core::Status s = session.Prepare(frame, fixture.level); s.ok()) {
      service::SolveCharacters(session.ground(), session.states(), 0,
                               session.frame().characters.size(), &session.frame());
      service::EncodeCorrections(session.frame(), &answer);
      RequireFinite(answer);
    } else {
      fuzz::RequireBoundedMessage(s);
    }
    if (core::Status s = service::DecodeFrame(frame, defaults, limits, &stateless); s.ok()) {
      service::SolveCharacters(*fixture.level, {}, 0, stateless.characters.size(), &stateless);
      service::EncodeCorrections(stateless, &answer);
      RequireFinite(answer);
    } else {
      fuzz::RequireBoundedMessage(s);
    }
  }
  return 0;
}
