# keel_base: what every keel library shares and nothing else (header-only): the exception types
# (error.hpp). It depends on nothing.
add_library(keel_base INTERFACE)
target_include_directories(keel_base INTERFACE $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
                                              $<INSTALL_INTERFACE:include/keel>)
