if(NOT TARGET vkface_train)
    return()
endif()
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
if(sources)
    # The evaluator's and the trainable network's cases take about a minute each under the sanitizers, and
    # the shipped models' regression clip renders ~1,200 frames, so that pass (which runs the trainer's own
    # cases) leaves them to the default one.
    vkface_test_binary(train_tests SOURCES ${sources} LIBS vkface_train SLOW
                       "EvaluationTest.*:TrainableNetworkTest.*:ShippedModelsTest.*")
endif()
