# Runs one bad-input case: the CLI on a file, asserting its exit code and that
# its combined output matches a regex. Arguments: CLI, FILE, ARGS (;-list),
# EXIT, REGEX.
execute_process(COMMAND "${CLI}" check "${FILE}" ${ARGS}
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err TIMEOUT 30)
set(all "${out}${err}")
if(NOT rc STREQUAL "${EXIT}")
  message(FATAL_ERROR "exit code ${rc}, expected ${EXIT}\n${all}")
endif()
if(NOT all MATCHES "${REGEX}")
  message(FATAL_ERROR "output does not match '${REGEX}':\n${all}")
endif()
if(NOT EXIT STREQUAL "0" AND NOT err MATCHES "lucent: error: ")
  message(FATAL_ERROR "no 'lucent: error:' line on stderr:\n${err}")
endif()
