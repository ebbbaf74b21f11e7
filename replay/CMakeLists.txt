# Match logs, two targets (DESIGN.md "Match logs"):
#  omni::replay_format — the .omlog format: framing, checksums, compression, index,
#    frame encoding; writer and reader. On proto alone; the server links it to write.
#  omni::replay_viewer — the match viewer page (one page for a recording and for the
#    server's live view) and the frames as the page reads them. On the format; the
#    server links it to serve the live view.
#  omni::replay — the replay tools: summary, seek, robot series, re-simulation check,
#    HTML viewer, SSL log files. Uses the format and the server's match runtime.

add_library(omni_replay_format
  format/log_format.cpp
  format/log_writer.cpp
  format/log_reader.cpp
  format/frame_codec.cpp
  format/control_codec.cpp
)
add_library(omni::replay_format ALIAS omni_replay_format)
omni_include_root(omni_replay_format replay/format)
target_link_libraries(omni_replay_format PUBLIC omni::core omni::proto Threads::Threads PRIVATE ZLIB::ZLIB omni::warnings)

add_library(omni_replay_viewer viewer/viewer_page.cpp)
add_library(omni::replay_viewer ALIAS omni_replay_viewer)
omni_include_root(omni_replay_viewer replay/viewer)
target_link_libraries(omni_replay_viewer PUBLIC omni::replay_format nlohmann_json::nlohmann_json PRIVATE omni::warnings)

add_library(omni_replay
  tools/recording.cpp
  tools/seek.cpp
  tools/summary.cpp
  tools/verify.cpp
  tools/html_viewer.cpp
  tools/ssl_log.cpp
)
add_library(omni::replay ALIAS omni_replay)
omni_include_root(omni_replay replay/tools)
target_link_libraries(omni_replay PUBLIC omni::replay_format omni::replay_viewer omni::server_record nlohmann_json::nlohmann_json PRIVATE omni::warnings)
