# Deployment files checked offline: the Kubernetes manifest's structure (python3-yaml).
execute_process(COMMAND /usr/bin/python3 -c "import yaml" RESULT_VARIABLE yaml_ok
                OUTPUT_QUIET ERROR_QUIET)
if(yaml_ok EQUAL 0)
  add_test(NAME k8s_manifest
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/k8s_manifest_test.py
      ${PROJECT_SOURCE_DIR}/deploy/k8s/disktune.yaml)
  set_tests_properties(k8s_manifest PROPERTIES LABELS deploy TIMEOUT 60)
else()
  message(STATUS "k8s_manifest: /usr/bin/python3 has no yaml (python3-yaml); not registered")
endif()
