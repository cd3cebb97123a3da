"""Helpers the tests share (not tests themselves): tests import them as `helpers.NAME`."""
