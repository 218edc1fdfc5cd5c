#pragma once
// Private to core/furniture: the Java .properties format of Sweet Home 3D catalogues
// (PluginFurnitureCatalog.properties): ISO-8859-1 text, "key=value", "key: value" or "key value",
// '#' / '!' comments, '\' line continuations and \t \n \r \f \uXXXX escapes. Values come back as
// UTF-8.
#include <map>
#include <string>

namespace pose_aware_depth {
namespace furniture_detail {

/// Key -> value (UTF-8). A key given twice keeps its last value, as java.util.Properties does.
std::map<std::string, std::string> parseJavaProperties(const std::string& latin1_text);

}  // namespace furniture_detail
}  // namespace pose_aware_depth
