// The exit status every host tool uses (docs/JOINTCTL.md, "Exit status"), so a script can tell a
// typo from a missing file from a joint that said no, whichever tool it ran.
#pragma once

namespace tjc::tools {

enum Exit : int {
  kOk = 0,
  kNegative = 1,   // the run completed with a negative result: checks failed, errors in the data
  kUsage = 2,      // bad option, number out of range, options that do not go together
  kNoAnswer = 3,   // the joint (or bench target) did not answer
  kRefused = 4,    // the joint answered no (error_report)
  kFault = 5,      // the joint is (or went) in the fault state
  kTransport = 6,  // the bus would not take a frame, or SocketCAN is not there
  kMismatch = 7,   // protocol version or spec hash differs
  kInput = 8,      // an input file cannot be read or is not acceptable (not a regular file, too
                   // large, invalid configuration or scenario)
  kOutput = 9,   // an output file cannot be created, written, flushed or closed, or it is an input
  kHelper = 10,  // a helper program (the plotter) could not run or failed
};

}  // namespace tjc::tools
