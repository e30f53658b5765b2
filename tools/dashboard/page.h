#pragma once
// The dashboard's one page: HTML, CSS and JavaScript inline (nothing is fetched from elsewhere).
#include <string>

namespace railsan::dashboard {

const std::string& page_html();

}  // namespace railsan::dashboard
