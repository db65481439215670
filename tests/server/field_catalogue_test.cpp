// Every numeric and enum field of every request, found by reflection (so a field added to the
// proto is covered without editing this test): a non-finite value in a floating-point field,
// and an out-of-range value in an enum field, is a violation naming that field, never a silent
// default or a computation.

#include <google/protobuf/descriptor.h>
#include <google/protobuf/message.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "apsis/server/fit.hpp"
#include "apsis/server/validation.hpp"

namespace apsis::server {
namespace {

using google::protobuf::FieldDescriptor;
using google::protobuf::Message;
using Validator = std::function<std::vector<FieldViolation>(const Message&)>;

struct RequestCase {
  std::string name;
  std::function<std::unique_ptr<Message>()> valid;  // a request that passes validation
  Validator validate;
};

v1::PlanTransferRequest valid_plan() {
  v1::PlanTransferRequest request;
  request.set_thrust_to_mass_n_per_kg(1.0);
  request.set_history_step_s(600.0);
  return request;
}

std::vector<RequestCase> request_cases() {
  return {
      {"PlanTransfer", [] { return std::make_unique<v1::PlanTransferRequest>(valid_plan()); },
       [](const Message& m) {
         return validate_plan_transfer(static_cast<const v1::PlanTransferRequest&>(m));
       }},
      {"SweepThrustLevels",
       [] {
         auto request = std::make_unique<v1::SweepThrustLevelsRequest>();
         request->add_thrust_to_mass_n_per_kg(1.0);
         return request;
       },
       [](const Message& m) {
         return validate_sweep(static_cast<const v1::SweepThrustLevelsRequest&>(m));
       }},
      {"TradePropellantAgainstTime",
       [] {
         auto request = std::make_unique<v1::TradePropellantAgainstTimeRequest>();
         request->set_thrust_to_mass_n_per_kg(1.0);
         request->add_max_transfer_time_s(1e5);
         return request;
       },
       [](const Message& m) {
         return validate_trade(static_cast<const v1::TradePropellantAgainstTimeRequest&>(m));
       }},
      {"FitControlHistory",
       [] {
         auto request = std::make_unique<v1::FitControlHistoryRequest>();
         *request->mutable_transfer() = valid_plan();
         request->set_phase(v1::FIT_PHASE_ALL);
         request->set_basis(v1::FIT_BASIS_FOURIER);
         request->set_max_residual(1e-4);
         return request;
       },
       [](const Message& m) {
         return validate_fit_request(static_cast<const v1::FitControlHistoryRequest&>(m));
       }},
      {"StreamTrajectory",
       [] {
         auto request = std::make_unique<v1::StreamTrajectoryRequest>();
         *request->mutable_transfer() = valid_plan();
         return request;
       },
       [](const Message& m) {
         return validate_stream(static_cast<const v1::StreamTrajectoryRequest&>(m));
       }},
      {"ExportTrajectory",
       [] {
         auto request = std::make_unique<v1::ExportTrajectoryRequest>();
         *request->mutable_transfer() = valid_plan();
         request->set_format(v1::EXPORT_FORMAT_OEM);
         return request;
       },
       [](const Message& m) {
         return validate_export(static_cast<const v1::ExportTrajectoryRequest&>(m));
       }},
  };
}

// One field to corrupt: its dotted path from the request and how to reach it.
struct FieldPath {
  std::string path;
  std::vector<const FieldDescriptor*> chain;  // messages to descend, then the field itself
};

void collect(const google::protobuf::Descriptor* type, const std::string& prefix,
             std::vector<const FieldDescriptor*> chain, int depth, std::vector<FieldPath>* out) {
  for (int i = 0; i < type->field_count(); ++i) {
    const FieldDescriptor* field = type->field(i);
    std::vector<const FieldDescriptor*> here = chain;
    here.push_back(field);
    const std::string path = prefix + field->name();
    if (field->cpp_type() == FieldDescriptor::CPPTYPE_MESSAGE) {
      if (!field->is_repeated() && depth < 3) collect(field->message_type(), path + ".", here, depth + 1, out);
    } else if (field->cpp_type() == FieldDescriptor::CPPTYPE_DOUBLE ||
               field->cpp_type() == FieldDescriptor::CPPTYPE_FLOAT ||
               field->cpp_type() == FieldDescriptor::CPPTYPE_ENUM) {
      out->push_back({path, here});
    }
  }
}

// Sets the field at the end of `chain` (the last element of a repeated field) to `value`, or
// its enum to `enum_value`. Returns the name the violation should carry.
std::string corrupt(Message* request, const FieldPath& target, double value, int enum_value) {
  Message* message = request;
  for (std::size_t i = 0; i + 1 < target.chain.size(); ++i) {
    message = message->GetReflection()->MutableMessage(message, target.chain[i]);
  }
  const FieldDescriptor* field = target.chain.back();
  const auto* reflection = message->GetReflection();
  std::string name = target.path;
  if (field->is_repeated()) {
    name += "[" + std::to_string(reflection->FieldSize(*message, field)) + "]";
  }
  switch (field->cpp_type()) {
    case FieldDescriptor::CPPTYPE_DOUBLE:
      field->is_repeated() ? reflection->AddDouble(message, field, value)
                           : reflection->SetDouble(message, field, value);
      break;
    case FieldDescriptor::CPPTYPE_FLOAT:
      field->is_repeated() ? reflection->AddFloat(message, field, static_cast<float>(value))
                           : reflection->SetFloat(message, field, static_cast<float>(value));
      break;
    default:
      field->is_repeated() ? reflection->AddEnumValue(message, field, enum_value)
                           : reflection->SetEnumValue(message, field, enum_value);
  }
  return name;
}

bool names(const std::vector<FieldViolation>& violations, const std::string& field) {
  return std::any_of(violations.begin(), violations.end(),
                     [&](const FieldViolation& v) { return v.field == field; });
}

TEST(FieldCatalogue, TheValidRequestsAreValid) {
  for (const RequestCase& c : request_cases()) {
    const auto violations = c.validate(*c.valid());
    EXPECT_TRUE(violations.empty()) << c.name << ": " << violations.front().field << " "
                                    << violations.front().description;
  }
}

TEST(FieldCatalogue, EveryNonFiniteNumberAndUnknownEnumIsNamed) {
  int checked = 0;
  for (const RequestCase& c : request_cases()) {
    std::vector<FieldPath> fields;
    collect(c.valid()->GetDescriptor(), "", {}, 0, &fields);
    for (const FieldPath& target : fields) {
      const bool is_enum = target.chain.back()->cpp_type() == FieldDescriptor::CPPTYPE_ENUM;
      const std::vector<double> values =
          is_enum ? std::vector<double>{0.0}
                  : std::vector<double>{std::numeric_limits<double>::quiet_NaN(),
                                        std::numeric_limits<double>::infinity(),
                                        -std::numeric_limits<double>::infinity()};
      for (const double value : values) {
        const auto request = c.valid();
        const std::string name = corrupt(request.get(), target, value, 1000);
        const auto violations = c.validate(*request);
        EXPECT_TRUE(names(violations, name))
            << c.name << ": " << name << " = " << (is_enum ? "enum 1000" : std::to_string(value))
            << " was not named (" << violations.size() << " violations"
            << (violations.empty() ? "" : ", first: " + violations.front().field) << ")";
        ++checked;
      }
    }
  }
  std::printf("checked %d corrupted requests\n", checked);
  EXPECT_GT(checked, 100);
}

}  // namespace
}  // namespace apsis::server
