// commands.h - the CLI's subcommands. Each registers its options on a CLI11 app and runs from the
// parsed options; a command returns the process exit code (0 ok, 1 bad input, 2 usage).
#pragma once

#include <CLI/CLI.hpp>

namespace aff::cli {

void eval_register(CLI::App& app, int& exit_code);
void mask_register(CLI::App& app, int& exit_code);
void reward_register(CLI::App& app, int& exit_code);
void embed_register(CLI::App& app, int& exit_code);
void segment_register(CLI::App& app, int& exit_code);
void derive_register(CLI::App& app, int& exit_code);
void validate_register(CLI::App& app, int& exit_code);
void import_register(CLI::App& app, int& exit_code);
void export_register(CLI::App& app, int& exit_code);
void stats_register(CLI::App& app, int& exit_code);    // cli/stats_cmd.cpp
void review_register(CLI::App& app, int& exit_code);   // review/review_cmd.cpp
void infer_register(CLI::App& app, int& exit_code);    // net/infer_cmd.cpp
void judge_register(CLI::App& app, int& exit_code);    // net/judge_cmd.cpp
void rewrite_register(CLI::App& app, int& exit_code);  // net/rewrite_cmd.cpp
void engine_register(CLI::App& app, int& exit_code);   // net/engine_cmd.cpp
void model_register(CLI::App& app, int& exit_code);    // cli/model_cmd.cpp
void preprocess_register(CLI::App& app, int& exit_code);  // cli/preprocess_cmd.cpp (Qwen2.5-VL image processor)
void tokenize_register(CLI::App& app, int& exit_code);  // cli/tokenize_cmd.cpp

}  // namespace aff::cli
