#pragma once
// Checks on the raw text of a URDF before any XML parser sees it (private to the model module).
//
// urdfdom parses with TinyXML 2.6, which descends one C++ call per nested element (40 000 levels
// overflow an 8 MiB stack; a few thousand overflow the daemon's 64 KiB non-loop threads) and
// which reads past the end of its buffer on an unterminated comment, CDATA section or quoted
// attribute value. This check walks the text once, iteratively, tokenising it exactly where
// TinyXML does (comments end at the first "-->", CDATA at the first "]]>", other "<!" and "<?"
// markup at the first '>', start tags at the first '>' outside quotes), so that the depth it
// counts is the depth TinyXML will recurse to, and refuses what would be unsafe or ambiguous.

#include <cstddef>
#include <string>
#include <string_view>

namespace ctracc::model::detail {

/// Largest URDF accepted, in bytes (16 MiB). Real URDFs are kilobytes to a megabyte (meshes live
/// in their own files). TinyXML spends about 45 ns per byte of an attribute value and the text is
/// parsed twice (the loader's reading and urdfdom's), so this also bounds a load to about 2 s
/// and the two DOMs to a few hundred MB.
inline constexpr std::size_t kMaxUrdfBytes = std::size_t{16} * 1024 * 1024;
/// Deepest element nesting accepted. A URDF nests about 6 levels (robot > link > visual >
/// geometry > mesh); 64 levels of TinyXML recursion fit in a 64 KiB thread stack.
inline constexpr std::size_t kMaxXmlDepth = 64;
/// Most elements accepted in one file (bounds DOM memory and parse time).
inline constexpr std::size_t kMaxXmlElements = 200'000;
/// Most attributes accepted on one element (TinyXML checks each new attribute against all
/// earlier ones of the element: quadratic time). URDF elements have at most 6 (<inertia>).
inline constexpr std::size_t kMaxXmlAttributes = 32;
/// Most attributes accepted in one file (about 1.5 us each in TinyXML).
inline constexpr std::size_t kMaxXmlAttributesTotal = 500'000;

/// Throws UrdfError "SOURCE: reason" unless `text` is non-empty UTF-8 XML text (XML 1.0
/// characters only: no NUL or other control bytes) of at most kMaxUrdfBytes, whose markup is
/// closed (comments, CDATA, declarations, tags, quoted values, every element), whose end tags
/// match their start tags, and which stays within kMaxXmlDepth, kMaxXmlElements,
/// kMaxXmlAttributes and kMaxXmlAttributesTotal. Reasons about markup name the line: "SOURCE: line
/// 12: XML nested deeper than 64 elements". Iterative; its memory is bounded by kMaxXmlDepth.
void check_xml_text(std::string_view text, const std::string& source);

}  // namespace ctracc::model::detail
