// The raw text of a URDF is checked before urdfdom's XML parser (TinyXML, which recurses once
// per nesting level and reads past its buffer on unclosed markup) sees it: nesting depth, size,
// characters and closed markup, each refused with "SOURCE: line N: reason" or "SOURCE: reason".

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <sstream>
#include <string>

#include "ctracc/model/urdf_loader.hpp"
#include "small_stack_thread.hpp"

namespace {

using ctracc::model::Chain;
using ctracc::model::load_urdf_string;
using ctracc::model::UrdfError;

std::string read_file(const std::string& path) {
  std::ifstream f(path);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

const std::string kPuma = read_file(CTRACC_SOURCE_DIR "/config/urdf/puma560.urdf");
const std::string kTwoLink = read_file(CTRACC_SOURCE_DIR "/config/urdf/two_link_paper.urdf");

std::string error_of(const std::string& xml) {
  try {
    load_urdf_string(xml, "x.urdf");
  } catch (const UrdfError& e) {
    return e.what();
  }
  return "no error";
}

// <robot> holding `levels` nested <a> elements, one per line after the first.
std::string nested(int levels) {
  std::string xml = "<robot name=\"deep\"><link name=\"base\"/>\n";
  for (int i = 0; i < levels; ++i) xml += "<a>\n";
  for (int i = 0; i < levels; ++i) xml += "</a>";
  return xml + "</robot>";
}

// The PUMA with a <gazebo> subtree (which urdfdom ignores) nesting the document `depth` deep.
std::string puma_nested(int depth) {
  std::string extra = "<gazebo>";
  for (int i = 2; i < depth; ++i) extra += "<a>";
  for (int i = 2; i < depth; ++i) extra += "</a>";
  extra += "</gazebo>";
  std::string xml = kPuma;
  xml.insert(xml.rfind("</robot>"), extra);
  return xml;
}

std::string with_before_robot_end(std::string xml, const std::string& extra) {
  xml.insert(xml.rfind("</robot>"), extra);
  return xml;
}

TEST(UrdfText, DeepNestingIsRefusedBeforeTheParser) {
  // 40 000 levels overflowed TinyXML's recursion on the main thread (a segfault); the 65th
  // element (robot, then 64 <a>) is on line 65.
  EXPECT_EQ(error_of(nested(40000)), "x.urdf: line 65: XML nested deeper than 64 elements");
  EXPECT_EQ(error_of(nested(3000)), "x.urdf: line 65: XML nested deeper than 64 elements");
  EXPECT_EQ(error_of(nested(64)), "x.urdf: line 65: XML nested deeper than 64 elements");
}

TEST(UrdfText, SixtyFourLevelsAreAccepted) {
  EXPECT_EQ(load_urdf_string(puma_nested(64), "x.urdf").dof(), 6u);
  const std::string head = kPuma.substr(0, kPuma.rfind("</robot>"));
  const auto line = 1 + std::count(head.begin(), head.end(), '\n');
  EXPECT_EQ(error_of(puma_nested(65)),
            "x.urdf: line " + std::to_string(line) + ": XML nested deeper than 64 elements");
}

// The daemon's non-loop threads may have 64 KiB of stack. 3000 levels passed the old loader on
// the main thread and crashed there.
TEST(UrdfText, LoadsReturnCleanlyOnA64KiBStack) {
  std::string deep_error;
  Chain puma;
  Chain two_link;
  Chain puma_at_limit;
  ctracc::test::run_with_stack(ctracc::test::kDaemonMinThreadStackBytes, [&] {
    deep_error = error_of(nested(3000));
    puma = load_urdf_string(kPuma, "puma560.urdf");
    two_link = load_urdf_string(kTwoLink, "two_link_paper.urdf");
    puma_at_limit = load_urdf_string(puma_nested(64), "puma_deep.urdf");
  });
  EXPECT_EQ(deep_error, "x.urdf: line 65: XML nested deeper than 64 elements");
  EXPECT_EQ(puma.dof(), 6u);
  EXPECT_EQ(two_link.dof(), 2u);
  EXPECT_DOUBLE_EQ(two_link.joints[1].body.mass, 3.09);
  EXPECT_EQ(puma_at_limit.dof(), 6u);
}

TEST(UrdfText, MarkupThatIsNotNestingIsNotCounted) {
  std::string tags;
  for (int i = 0; i < 100; ++i) tags += "<a>";
  std::string siblings;
  for (int i = 0; i < 1000; ++i) siblings += "<b/>";
  // Comments, CDATA and a quoted attribute value full of start tags, 1000 empty siblings, a
  // DOCTYPE: none of it nests, and it all loads.
  const std::string extra = "<gazebo note=\"" + tags + "> >\"><![CDATA[" + tags + "]]>" + siblings +
                            "<!-- " + tags + " --></gazebo>";
  const std::string xml = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<!DOCTYPE robot>\n<!-- " +
                          tags + " -->" +
                          with_before_robot_end(kPuma.substr(kPuma.find("<robot")), extra);
  EXPECT_EQ(load_urdf_string(xml, "x.urdf").dof(), 6u);
}

TEST(UrdfText, UnclosedMarkupIsRefused) {
  // TinyXML steps past the end of its buffer on these (an unclosed comment, CDATA or quote).
  EXPECT_EQ(error_of("<robot name=\"r\">\n<!-- a comment"),
            "x.urdf: line 2: comment '<!--' is not closed by '-->'");
  EXPECT_EQ(error_of("<robot name=\"r\">\n\n<![CDATA[ data"),
            "x.urdf: line 3: CDATA section is not closed by ']]>'");
  EXPECT_EQ(error_of("<robot name=\"r\">\n<link name=\"base/>\n</robot>"),
            "x.urdf: line 2: attribute value in <link> is not closed by its quote");
  EXPECT_EQ(error_of("<robot name=\"r\">\n<link name=\"base\""),
            "x.urdf: line 2: start tag <link> is not closed by '>'");
  EXPECT_EQ(error_of("<robot name=\"r\"><link name=\"a\">\n</robot>"),
            "x.urdf: line 2: end tag '</robot>' does not close <link> of line 1");
  EXPECT_EQ(error_of("<robot name=\"r\">\n<link name=\"a\"/>"),
            "x.urdf: line 1: element <robot> is not closed");
  EXPECT_EQ(error_of("<robot name=\"r\"/>\n</robot>"),
            "x.urdf: line 2: end tag '</robot>' closes no element");
  EXPECT_EQ(error_of("<robot name=\"r\">< link/></robot>"),
            "x.urdf: line 1: '<' is not followed by an element name, '/', '!' or '?'");
  EXPECT_EQ(error_of("<?xml version=\"1.0\"\n<robot/>"),
            "x.urdf: line 1: processing instruction is not of the form <?name "
            "attribute=\"value\" ...?> (ASCII, no '>' inside, values without spaces)");
}

TEST(UrdfText, DeclarationsThatCouldHideElementsAreRefused) {
  // TinyXML reads a declaration's version="..." as a quoted string that may run past the '?>'
  // this check would stop at (and so past elements it would not count), or stops other "<?"
  // markup at a '>' inside it: only the plain form passes.
  std::string hidden;
  for (int i = 0; i < 100; ++i) hidden += "<a>";
  const std::string prefix = "x.urdf: line 1: processing instruction is not of the form";
  EXPECT_EQ(
      error_of("<?xml x=\" version=\"?>" + hidden + "\"?><robot name=\"r\"/>").rfind(prefix, 0),
      0u);
  EXPECT_EQ(error_of("<?php a > " + hidden + " ?><robot name=\"r\"/>").rfind(prefix, 0), 0u);
  EXPECT_EQ(error_of("<?xml version=\"1.0\" ?>\n<robot name=\"r\"><link name=\"a\"/></robot>"),
            "x.urdf: no revolute, continuous or prismatic joint between base link 'a' and tip "
            "link 'a'");
}

TEST(UrdfText, CharactersMustBeXmlText) {
  EXPECT_EQ(error_of(""), "x.urdf: is empty");
  EXPECT_EQ(error_of(" \n\t\r\n"), "x.urdf: is empty (white space only)");
  EXPECT_EQ(error_of(std::string("<robot name=\"r\">\0</robot>", 24)),
            "x.urdf: is not XML text (byte 0x00 at offset 16)");
  EXPECT_EQ(error_of("\x89PNG\r\n\x1a\n"), "x.urdf: is not XML text (byte 0x89 at offset 0)");
  EXPECT_EQ(error_of("<robot name=\"\x01\"/>"), "x.urdf: is not XML text (byte 0x01 at offset 13)");
  // Invalid UTF-8: a lead byte without its continuation (TinyXML would step over the quote),
  // an overlong '/', a surrogate, U+FFFE, a lead byte at the very end.
  EXPECT_EQ(error_of("<robot name=\"\xE2\"/>"), "x.urdf: is not XML text (byte 0x22 at offset 14)");
  EXPECT_EQ(error_of("<robot name=\"\xC0\xAF\"/>"),
            "x.urdf: is not XML text (byte 0xc0 at offset 13)");
  EXPECT_EQ(error_of("<robot name=\"\xED\xA0\x80\"/>"),
            "x.urdf: is not XML text (byte 0xa0 at offset 14)");
  EXPECT_EQ(error_of("<robot name=\"\xEF\xBF\xBE\"/>"),
            "x.urdf: is not XML text (byte 0xef at offset 13)");
  EXPECT_EQ(error_of("<robot/>\xF0"), "x.urdf: is not XML text (byte 0xf0 at offset 8)");
  // Real UTF-8 is text: a byte-order mark, an umlaut in a comment, a CJK link name.
  std::string utf8 =
      "\xEF\xBB\xBF<!-- M\xC3\xBCller -->" + kTwoLink.substr(kTwoLink.find("<robot"));
  const std::string name = "\xE9\x93\xBE";
  const std::size_t at = utf8.find("link2");
  utf8.replace(utf8.find("link2", at + 1), 5, name);  // the link itself, then its joint's child
  utf8.replace(at, 5, name);
  const Chain chain = load_urdf_string(utf8, "x.urdf");
  EXPECT_EQ(chain.tip_link, name);
}

TEST(UrdfText, SizeAndCountLimits) {
  const std::string too_big(std::size_t{16} * 1024 * 1024 + 1, ' ');
  EXPECT_EQ(error_of(too_big),
            "x.urdf: is 16777217 bytes, more than the 16777216 bytes (16 MiB) a URDF may have");
  std::string attributes = "<robot name=\"r\"><link";
  for (int i = 0; i < 33; ++i) attributes += " a" + std::to_string(i) + "=\"\"";
  EXPECT_EQ(error_of(attributes + "/></robot>"),
            "x.urdf: line 1: element <link> has more than 32 attributes");
  std::string many = "<robot name=\"r\">";
  for (int i = 0; i < 20000; ++i) {
    many += "<a";
    for (int k = 0; k < 26; ++k) many += " a" + std::to_string(k) + "=\"\"";
    many += "/>";
  }
  EXPECT_EQ(error_of(many + "</robot>"), "x.urdf: line 1: more than 500000 XML attributes");
  std::string elements = "<robot name=\"r\">";
  for (int i = 0; i < 200000; ++i) elements += "<a/>";
  EXPECT_EQ(error_of(elements + "</robot>"), "x.urdf: line 1: more than 200000 XML elements");
}

TEST(UrdfText, SyntaxErrorsTheParserFindsNameTheLine) {
  EXPECT_EQ(error_of("<robot name=\"r\">\n<link name=\"a\" name=\"b\"/></robot>"),
            "x.urdf: line 2: XML syntax error: Error parsing Element.");
  EXPECT_EQ(error_of("<?xml version=\"1.0\"?><urdf/>"), "x.urdf: no <robot> element");
}

}  // namespace
