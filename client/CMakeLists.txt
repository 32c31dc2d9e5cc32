# footfall::client: the engine-side library (issue 4). Never links Embree.
