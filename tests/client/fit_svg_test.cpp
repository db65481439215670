// `apsis fit --plot`: the SVG is well-formed XML (checked by a small parser here, and by
// python3's xml.etree in the end-to-end test) with one panel pair per arc with samples.

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "apsis/client/fit.hpp"
#include "xml_summary.hpp"

namespace apsis::client {
namespace {

namespace v1 = apsis::v1;
using testing::parse_xml;
using testing::XmlSummary;

int count(const std::vector<std::string>& classes, const std::string& name) {
  int n = 0;
  for (const std::string& c : classes) n += c == name ? 1 : 0;
  return n;
}

// A response with `arcs` arcs of `samples` samples: a smooth history and a fit off by a
// residual that varies over decades (exactly zero at the first sample).
v1::FitControlHistoryResponse response_with(int arcs, int samples) {
  v1::FitControlHistoryResponse response;
  for (int a = 0; a < arcs; ++a) {
    v1::ArcFit* fit = response.add_fits();
    fit->set_arc_index(2 * a);
    fit->set_phase(a == 1 ? v1::PHASE_PLANE_CHANGE : v1::PHASE_FIRST_BURN);
    fit->set_quantity(a == 1 ? v1::FIT_QUANTITY_INCLINATION_DEG : v1::FIT_QUANTITY_ECCENTRICITY);
    fit->set_basis(v1::FIT_BASIS_FOURIER);
    for (int c = 0; c < 5; ++c) fit->add_coefficients(1.0 / (c + 1));
    fit->set_max_residual(1e-3);
    for (int s = 0; s < samples; ++s) {
      const double t_s = 1000.0 * a + s;
      v1::FitSample* sample = fit->add_samples();
      sample->set_time_s(t_s);
      sample->set_value(std::sin(t_s / 100.0));
      sample->set_fit(sample->value() + (s == 0 ? 0.0 : 1e-3 * std::pow(10.0, -(s % 12))));
    }
  }
  return response;
}

TEST(FitSvg, IsWellFormedWithOnePanelPairPerArc) {
  for (const int arcs : {1, 3, 5}) {
    const XmlSummary xml = parse_xml(fit_svg(response_with(arcs, 50)));
    ASSERT_TRUE(xml.well_formed) << xml.error;
    EXPECT_EQ(count(xml.classes, "panel-pair"), arcs);
    EXPECT_EQ(count(xml.classes, "panel history"), arcs);
    EXPECT_EQ(count(xml.classes, "panel residual"), arcs);
    EXPECT_EQ(count(xml.classes, "history"), arcs);
    EXPECT_EQ(count(xml.classes, "fit"), arcs);
    EXPECT_EQ(count(xml.classes, "difference"), arcs);
  }
}

TEST(FitSvg, HasALegendPerHistoryPanelAnOverviewAndHoursOnTheTimeAxis) {
  v1::FitControlHistoryResponse response = response_with(3, 50);
  response.set_transfer_time_s(7200.0);
  const std::string svg = fit_svg(response);
  const XmlSummary xml = parse_xml(svg);
  ASSERT_TRUE(xml.well_formed) << xml.error;
  EXPECT_EQ(count(xml.classes, "legend"), 3);
  EXPECT_EQ(count(xml.classes, "overview"), 1);
  EXPECT_EQ(count(xml.classes, "overview-arc"), 3);
  EXPECT_EQ(count(xml.classes, "overview-e") + count(xml.classes, "overview-i"), 3);
  EXPECT_NE(svg.find("time since start of transfer (h)"), std::string::npos);
  EXPECT_NE(svg.find(">2 h<"), std::string::npos) << "the overview ends at the transfer time";
  // The fit is dashed and thinner than the history, so the history shows under it.
  EXPECT_NE(svg.find("class=\"fit\" fill=\"none\" stroke=\"red\" stroke-width=\"1.2\" "
                     "stroke-dasharray"),
            std::string::npos);
  EXPECT_NE(svg.find("class=\"history\" fill=\"none\" stroke=\"#555\" stroke-width=\"3\""),
            std::string::npos);
}

TEST(FitSvg, ResidualPanelHasDecadeLinesOfItsLogAxis) {
  const XmlSummary xml = parse_xml(fit_svg(response_with(1, 50)));
  ASSERT_TRUE(xml.well_formed) << xml.error;
  // Differences from 1e-3 down to 1e-14, and an exact zero drawn at the floor: many decades.
  EXPECT_GE(count(xml.classes, "decade"), 10);
}

TEST(FitSvg, ArcsWithoutSamplesGetNoPanels) {
  v1::FitControlHistoryResponse response = response_with(2, 10);
  response.mutable_fits(0)->clear_samples();
  const XmlSummary xml = parse_xml(fit_svg(response));
  ASSERT_TRUE(xml.well_formed) << xml.error;
  EXPECT_EQ(count(xml.classes, "panel-pair"), 1);
}

TEST(FitSvg, ConstantHistoryStillDrawsFiniteCoordinates) {
  v1::FitControlHistoryResponse response = response_with(1, 10);
  for (v1::FitSample& s : *response.mutable_fits(0)->mutable_samples()) {
    s.set_value(0.5);
    s.set_fit(0.5);
  }
  const std::string svg = fit_svg(response);
  EXPECT_TRUE(parse_xml(svg).well_formed);
  EXPECT_EQ(svg.find("nan"), std::string::npos);
  EXPECT_EQ(svg.find("inf"), std::string::npos);
}

TEST(FitSvg, TheSmallParserRejectsBrokenXml) {
  EXPECT_FALSE(parse_xml("<svg><g></svg>").well_formed);
  EXPECT_FALSE(parse_xml("<svg a=\"1></svg>").well_formed);
  EXPECT_FALSE(parse_xml("<svg>&bogus;</svg>").well_formed);
  EXPECT_TRUE(parse_xml("<?xml version=\"1.0\"?>\n<svg><g a=\"b\"/></svg>\n").well_formed);
}

TEST(FitRequest, CarriesTheTransferAndTheSizeGiven) {
  FitInputs inputs;
  inputs.thrust_to_mass_n_per_kg = 0.1;
  inputs.transfer.target_radius_km = 42164.0;
  inputs.phase = parse_fit_phase("plane-change");
  inputs.basis = parse_fit_basis("polynomial");
  inputs.max_residual = 1e-6;
  inputs.replay = true;
  const v1::FitControlHistoryRequest request = make_fit_request(inputs);
  EXPECT_EQ(request.transfer().thrust_to_mass_n_per_kg(), 0.1);
  EXPECT_EQ(request.transfer().target_orbit().radius_km(), 42164.0);
  EXPECT_EQ(request.phase(), v1::FIT_PHASE_PLANE_CHANGE);
  EXPECT_EQ(request.basis(), v1::FIT_BASIS_POLYNOMIAL);
  EXPECT_EQ(request.size_case(), v1::FitControlHistoryRequest::kMaxResidual);
  EXPECT_TRUE(request.replay());
  EXPECT_FALSE(request.find_smallest_uplink());
  inputs.find_smallest_uplink = true;
  EXPECT_TRUE(make_fit_request(inputs).find_smallest_uplink());
  // The search's flights fly the perturbation too: it needs no --replay.
  inputs.replay = false;
  inputs.thrust_error_percent = -2.0;
  EXPECT_NO_THROW(check_perturbation_flags(inputs));
  inputs.find_smallest_uplink = false;
  EXPECT_THROW(check_perturbation_flags(inputs), std::exception);
  EXPECT_THROW(parse_fit_phase("coast"), std::exception);
  EXPECT_THROW(parse_fit_basis("spline"), std::exception);
}

TEST(FitTable, SmallestUplinkIsOneRowPerArcAfterTheFits) {
  v1::FitControlHistoryResponse response = response_with(2, 10);
  EXPECT_EQ(fit_table(response).find("smallest uplink"), std::string::npos);  // not asked
  v1::UplinkArc* found = response.add_smallest_uplink();
  found->set_arc_index(0);
  found->set_phase(v1::PHASE_RECIRCULARIZATION);
  found->set_coefficients(7);
  found->set_samples(1126);
  found->set_compression_ratio(1126.0 / 7.0);
  found->set_final_inclination_error_deg(-2.5e-3);
  found->set_transfer_time_error_s(39367.4);
  found->set_guided_flights(8);
  found->set_lands(true);
  // 0: no count up to the fitted one lands.
  v1::UplinkArc* none = response.add_smallest_uplink();
  none->set_arc_index(1);
  none->set_phase(v1::PHASE_PLANE_CHANGE);
  none->set_samples(40);
  none->set_guided_flights(1);
  const std::string table = fit_table(response);
  const auto header = table.find("smallest uplink");
  ASSERT_NE(header, std::string::npos) << table;
  EXPECT_LT(table.find("transfer time"), header);  // after the fit table, in the same renderer
  std::vector<std::string> rows;
  for (std::size_t at = table.find('\n', header) + 1; at < table.size();) {
    const std::size_t end = table.find('\n', at);
    rows.push_back(table.substr(at, end - at));
    at = end + 1;
  }
  ASSERT_EQ(rows.size(), 3u) << table;  // the column header and one row per arc
  for (const char* column :
       {"count", "samples", "ratio", "da/a", "de", "di_deg", "dv_mps", "dt_s", "flights"}) {
    EXPECT_NE(rows[0].find(column), std::string::npos) << column;
  }
  EXPECT_NE(rows[1].find("recircularization"), std::string::npos) << rows[1];
  EXPECT_NE(rows[1].find(" 7 "), std::string::npos) << rows[1];
  EXPECT_NE(rows[1].find(" 1126 "), std::string::npos) << rows[1];
  EXPECT_NE(rows[1].find(" 160.9 "), std::string::npos) << rows[1];
  EXPECT_NE(rows[1].find("-2.500e-03"), std::string::npos) << rows[1];
  EXPECT_NE(rows[1].find(" 39367.4 "), std::string::npos) << rows[1];
  EXPECT_NE(rows[2].find("none"), std::string::npos) << rows[2];
  EXPECT_EQ(rows[2].find("inf"), std::string::npos) << rows[2];
}

}  // namespace
}  // namespace apsis::client
